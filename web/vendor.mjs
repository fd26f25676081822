// Copies the pinned libraries the app serves from node_modules into app/vendor/, with their
// licences: `npm ci && npm run vendor`. The output is committed, so building and running
// mammasim needs no Node.js; re-run after changing a version in package.json.
import { copyFileSync, mkdirSync, readFileSync, writeFileSync } from 'node:fs';

const out = new URL('./app/vendor/', import.meta.url);
mkdirSync(out, { recursive: true });
const files = [
  ['three/build/three.module.js', 'three.module.js'],
  ['three/build/three.core.js', 'three.core.js'],
  ['three/examples/jsm/controls/OrbitControls.js', 'OrbitControls.js'],
  ['uplot/dist/uPlot.esm.js', 'uPlot.esm.js'],
  ['uplot/dist/uPlot.min.css', 'uPlot.min.css'],
];
for (const [from, to] of files) {
  copyFileSync(new URL(`./node_modules/${from}`, import.meta.url), new URL(to, out));
}
let licences = 'Libraries vendored into the mammasim app (web/vendor.mjs copies them).\n';
for (const name of ['three', 'uplot']) {
  const pkg = JSON.parse(readFileSync(new URL(`./node_modules/${name}/package.json`, import.meta.url)));
  const text = readFileSync(new URL(`./node_modules/${name}/LICENSE`, import.meta.url), 'utf8');
  licences += `\n=== ${name} ${pkg.version} (${pkg.license}) ===\n${text}`;
}
writeFileSync(new URL('LICENSES.txt', out), licences);
console.log(`vendored ${files.length} files into app/vendor/`);
