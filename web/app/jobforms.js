// The new-job forms, one per job kind. Each field's key is the JSON pointer of the spec
// value it sets, so a problem document's `pointer` lands next to the field that caused it;
// whatever a form does not show is in its `base` spec (and in the JSON editor below it).

const material = (at, m) => [
  { key: `${at}/model`, label: 'model', type: 'select', options: ['neo_hookean', 'mooney_rivlin'], value: m.model },
  { key: `${at}/c10_kpa`, label: 'C10', unit: 'kPa', value: m.c10_kpa },
  { key: `${at}/c01_kpa`, label: 'C01', unit: 'kPa', value: m.c01_kpa ?? 0, showIf: (v) => v[`${at}/model`] === 'mooney_rivlin' },
  ...(m.c11_kpa !== undefined
    ? [
        { key: `${at}/c11_kpa`, label: 'C11', unit: 'kPa', value: m.c11_kpa, showIf: (v) => v[`${at}/model`] === 'mooney_rivlin' },
        { key: `${at}/c20_kpa`, label: 'C20', unit: 'kPa', value: m.c20_kpa, showIf: (v) => v[`${at}/model`] === 'mooney_rivlin' },
        { key: `${at}/c02_kpa`, label: 'C02', unit: 'kPa', value: m.c02_kpa, showIf: (v) => v[`${at}/model`] === 'mooney_rivlin' },
      ]
    : []),
  { key: `${at}/nu`, label: 'Poisson ratio ν', unit: '–', value: m.nu, help: '0.495: nearly incompressible tissue; below 0.5' },
  ...(m.density_kg_m3 !== undefined ? [{ key: `${at}/density_kg_m3`, label: 'density', unit: 'kg/m³', value: m.density_kg_m3 }] : []),
];

const ELEMENT = {
  label: 'element',
  type: 'select',
  options: ['default', 'mini', 'tet4', 'tet10'],
  value: 'default',
  help: 'default: the locking-free mixed tet; tet4 locks at ν near 0.5',
};

const BREAST = { model: 'neo_hookean', c10_kpa: 0.54, nu: 0.495, density_kg_m3: 1000 };
const CHESTWALL = { model: 'mooney_rivlin', c10_kpa: 5.0, c01_kpa: 5.0, nu: 0.495, density_kg_m3: 1000 };
const SEED_000_BREAST = { model: 'mooney_rivlin', c10_kpa: 0.3, c01_kpa: 0.31, c11_kpa: 2.25, c20_kpa: 4.72, c02_kpa: 3.8, nu: 0.495, density_kg_m3: 1000 };
const DAMPING = { damping_ratio: 0.2, damping_band_hz: [1, 10] };

export const POSTURES = {
  standing: [0, -9.81, 0],
  supine: [0, 0, -9.81],
  prone: [0, 0, 9.81],
};

/** The job kinds a form exists for, in the order the page offers them. */
export const KINDS = {
  static: {
    title: 'Static posture',
    blurb: 'The breast under gravity in a posture: shape, nipple displacement, stresses.',
    base: { kind: 'static', fixed: ['posterior'], landmarks: ['nipple_left', 'nipple_right'] },
    groups: [
      { title: 'Subject', fields: [{ key: '/mesh', label: 'mesh', type: 'mesh', value: 'phantom' }, { key: '/element', ...ELEMENT }] },
      { title: 'Breast tissue', fields: material('/materials/breast', BREAST) },
      { title: 'Chest wall', fields: material('/materials/chestwall', CHESTWALL), closed: true },
      {
        title: 'Loading',
        fields: [
          { key: '/gravity_m_s2', label: 'posture', type: 'posture', value: 'standing', help: 'gravity along the body (standing), towards the back (supine) or the front (prone)' },
          { key: '/fixed', label: 'fixed sets', type: 'list', value: 'posterior', help: 'node or facet sets held in place, comma separated' },
          { key: '/landmarks', label: 'landmarks', type: 'list', value: 'nipple_left, nipple_right', help: 'node sets reported in the result' },
          { key: '/steps', label: 'load steps', unit: '', value: 2, integer: true },
        ],
      },
    ],
  },
  compression: {
    title: 'Compression with a lesion',
    blurb: 'MRI-biopsy compression between two plates: where the lesion goes, within the clinical budget.',
    base: {
      kind: 'compression',
      breast: {
        fixed: ['posterior'],
        plates: [
          { name: 'compression', nodes: 'breast_surface_nodes', point_mm: [60, 0, 0], normal: [-1, 0, 0], travel_mm: [-46, 0, 0] },
          { name: 'immobilization', nodes: 'breast_surface_nodes', point_mm: [-60, 0, 0], normal: [1, 0, 0], travel_mm: [15, 0, 0] },
        ],
        solver: { residual_tol: 1e-6 },
      },
      lesion: { model: 'embedded', mesh: 'lesion_phantom_lesion' },
    },
    groups: [
      {
        title: 'Breast',
        fields: [
          { key: '/breast/mesh', label: 'mesh', type: 'mesh', value: 'lesion_phantom_host' },
          { key: '/breast/element', ...ELEMENT },
          ...material('/breast/materials/breast', { model: 'neo_hookean', c10_kpa: 1.1, nu: 0.495 }),
          ...material('/breast/materials/chestwall', { model: 'neo_hookean', c10_kpa: 5.0, nu: 0.495 }).map((f) => ({ ...f, label: `chest wall ${f.label}` })),
        ],
      },
      {
        title: 'Plates',
        fields: [
          { key: '/breast/plates/0/travel_mm/0', label: 'compression plate travel (x)', unit: 'mm', value: -46 },
          { key: '/breast/plates/1/travel_mm/0', label: 'immobilization plate travel (x)', unit: 'mm', value: 15 },
          { key: '/breast/steps', label: 'increments', value: 10, integer: true },
        ],
      },
      {
        title: 'Lesion',
        fields: [
          { key: '/lesion/material/model', label: 'model', type: 'select', options: ['neo_hookean'], value: 'neo_hookean' },
          { key: '/lesion/material/c10_kpa', label: 'lesion C10', unit: 'kPa', value: 4.2 },
          { key: '/lesion/material/nu', label: 'lesion Poisson ratio ν', unit: '–', value: 0.495 },
          { key: '/budget_minutes', label: 'clinical budget', unit: 'min', value: 30 },
        ],
      },
    ],
  },
  calibrate: {
    title: 'Calibration',
    blurb: 'Finds the tissue stiffness scale α from a lean-forward motion capture (seed 000, Eq. 19), with its confidence interval.',
    base: { kind: 'calibrate', subject: { materials: { chestwall: CHESTWALL } }, settings: { dynamics: { ...DAMPING } } },
    groups: [
      { title: 'Subject', fields: [{ key: '/subject/mesh', label: 'mesh', type: 'mesh', value: 'phantom_coarse' }, ...material('/subject/materials/breast', SEED_000_BREAST)] },
      {
        title: 'Motion capture',
        fields: [
          { key: '/trace', label: 'trace', type: 'trace', value: 'synthetic' },
          { key: '/trace/synthetic/alpha', label: 'twin α (the truth)', unit: '–', value: 7.25, showIf: (v) => v['/trace'] === 'synthetic' },
          { key: '/trace/synthetic/noise_mm', label: 'marker noise', unit: 'mm', value: 0.5, showIf: (v) => v['/trace'] === 'synthetic' },
          { key: '/trace/synthetic/seed', label: 'noise seed', value: 2026, integer: true, showIf: (v) => v['/trace'] === 'synthetic' },
        ],
      },
      {
        title: 'Search',
        fields: [
          { key: '/settings/interval/0', label: 'α from', unit: '–', value: 1 },
          { key: '/settings/interval/1', label: 'α to', unit: '–', value: 30 },
          { key: '/settings/epsilon', label: 'golden-section tolerance ε', unit: '–', value: 2 },
          { key: '/settings/refinement_step', label: 'refinement step', unit: '–', value: 0.25 },
          { key: '/settings/dynamics/dt_s', label: 'time step', unit: 's', value: 0.04 },
        ],
      },
    ],
  },
  dynamic: {
    title: 'Lean forward (dynamic)',
    blurb: 'The breast through a lean-forward motion at a given stiffness: nipple distance against time.',
    base: { kind: 'dynamic', subject: { materials: { chestwall: CHESTWALL } }, dynamics: { ...DAMPING }, motion: { lean_profile: { theta_start_deg: 1.87, standing_s: 0.3, hold_s: 0.5 } } },
    groups: [
      { title: 'Subject', fields: [{ key: '/subject/mesh', label: 'mesh', type: 'mesh', value: 'phantom_coarse' }, ...material('/subject/materials/breast', SEED_000_BREAST)] },
      {
        title: 'Motion',
        fields: [
          { key: '/alpha', label: 'stiffness scale α', unit: '–', value: 7.25 },
          { key: '/motion/lean_profile/theta_end_deg', label: 'lean angle', unit: '°', value: 45 },
          { key: '/motion/lean_profile/lean_s', label: 'lean duration', unit: 's', value: 3 },
          { key: '/dynamics/dt_s', label: 'time step', unit: 's', value: 0.02 },
        ],
      },
    ],
  },
  implant: {
    title: 'Implant',
    blurb: 'Breast augmentation before surgery (seed 003): a pocket cut under each breast and inflated to the implant volume, the implant set into it and the breast settled around it; the pocket pressure and the shape it gives.',
    base: {
      kind: 'implant',
      subject: { fixed: ['posterior'], landmarks: ['nipple_left', 'nipple_right'] },
      implants: [
        { name: 'left', footprint: { breast: 'left' } },
        { name: 'right', footprint: { breast: 'right' } },
      ],
    },
    groups: [
      { title: 'Subject', fields: [{ key: '/subject/mesh', label: 'mesh (a torso phantom)', type: 'mesh', value: 'phantom_coarse' }, { key: '/subject/element', ...ELEMENT, options: ['default', 'mini', 'tet4'] }, ...material('/subject/materials/breast', BREAST)] },
      { title: 'Chest wall', fields: material('/subject/materials/chestwall', { model: 'neo_hookean', c10_kpa: 5.0, nu: 0.495, density_kg_m3: 1000 }), closed: true },
      {
        title: 'Implants',
        fields: [
          { key: '/implants/0/volume_ml', label: 'left implant', unit: 'mL', value: 150 },
          { key: '/implants/0/footprint/fraction', label: 'left pocket footprint', unit: 'of the base radius', value: 0.8 },
          { key: '/implants/1/volume_ml', label: 'right implant', unit: 'mL', value: 150 },
          { key: '/implants/1/footprint/fraction', label: 'right pocket footprint', unit: 'of the base radius', value: 0.8 },
          { key: '/fill/type', label: 'fill', type: 'select', options: ['solid', 'gel', 'none'], value: 'solid', help: 'solid: the implant meshed in the pocket and settled (seed 003); gel: a fluid of a bulk modulus; none: the pocket held open' },
          { key: '/fill/material/c10_kpa', label: 'implant C1', unit: 'kPa', value: 0.71, showIf: (v) => v['/fill/type'] === 'solid' },
          { key: '/fill/material/model', label: 'implant model', type: 'select', options: ['neo_hookean'], value: 'neo_hookean', showIf: (v) => v['/fill/type'] === 'solid' },
          { key: '/fill/material/nu', label: 'implant ν', unit: '–', value: 0.495, showIf: (v) => v['/fill/type'] === 'solid' },
          { key: '/fill/bulk_modulus_kpa', label: 'gel bulk modulus', unit: 'kPa', value: 2000, showIf: (v) => v['/fill/type'] === 'gel' },
        ],
      },
      {
        title: 'Posture',
        fields: [
          { key: '/subject/gravity_m_s2', label: 'posture', type: 'posture', value: 'supine', help: 'supine, as seed 003; standing, which the paper could not do' },
          { key: '/subject/steps', label: 'load steps', value: 10, integer: true },
        ],
      },
    ],
  },
  bra_fit: {
    title: 'Bra fit',
    blurb: 'A bra on the subject: contact pressure on the skin, fabric strain, the shape it gives.',
    base: {
      kind: 'bra_fit',
      subject: { materials: { chestwall: CHESTWALL } },
      bra: {
        style: { offset_mm: 2, edge_mm: 20 },
        fabrics: {
          cup: { thickness_mm: 1.05, poisson: 0.32 },
          band: { thickness_mm: 0.75, poisson: 0.34 },
          strap: { thickness_mm: 0.75, young_kpa: 1318, poisson: 0.34 },
        },
        bending: true,
      },
      contact: { search_radius_mm: 25 },
    },
    groups: [
      { title: 'Subject', fields: [{ key: '/subject/mesh', label: 'mesh', type: 'mesh', value: 'phantom_coarse' }, { key: '/subject/element', ...ELEMENT }, ...material('/subject/materials/breast', BREAST)] },
      {
        title: 'Bra',
        fields: [
          { key: '/bra/style/coverage', label: 'cup coverage', unit: '0–1', value: 0.6 },
          { key: '/bra/style/band_height_mm', label: 'band height', unit: 'mm', value: 40 },
          { key: '/bra/style/strap_width_mm', label: 'strap width', unit: 'mm', value: 30 },
          { key: '/bra/style/strap_angle_deg', label: 'strap angle', unit: '°', value: 10 },
          { key: '/bra/style/wire', label: 'underwire', type: 'checkbox', value: true },
          { key: '/bra/fabrics/cup/young_kpa', label: 'cup fabric Young modulus', unit: 'kPa', value: 3500 },
          { key: '/bra/fabrics/band/young_kpa', label: 'band fabric Young modulus', unit: 'kPa', value: 1318 },
          { key: '/bra/pre_tension', label: 'band pre-tension', unit: 'strain', value: 0.2 },
        ],
      },
      {
        title: 'Contact and solver',
        fields: [
          { key: '/contact/penalty_kpa_per_mm', label: 'contact penalty', unit: 'kPa/mm', value: 10 },
          { key: '/steps', label: 'load steps', value: 5, integer: true },
        ],
      },
    ],
  },
};

/** Sets `value` at JSON pointer `pointer` in `doc`, making objects and arrays on the way. */
export function setPointer(doc, pointer, value) {
  const parts = pointer.split('/').slice(1).map((p) => p.replaceAll('~1', '/').replaceAll('~0', '~'));
  let at = doc;
  parts.forEach((p, i) => {
    const last = i === parts.length - 1;
    const key = Array.isArray(at) ? Number(p) : p;
    if (last) at[key] = value;
    else {
      if (at[key] === undefined || typeof at[key] !== 'object') at[key] = /^\d+$/.test(parts[i + 1]) ? [] : {};
      at = at[key];
    }
  });
  return doc;
}

/** The spec value of a field's raw form value. */
export function fieldValue(field, raw) {
  switch (field.type) {
    case 'mesh':
    case 'trace':
      return raw.startsWith('id:') ? { id: raw.slice(3) } : raw;
    case 'posture':
      return POSTURES[raw];
    case 'list':
      return raw.split(',').map((s) => s.trim()).filter(Boolean);
    case 'checkbox':
      return !!raw;
    case 'select':
      return raw;
    default: {
      // a number field: what does not parse goes to the API as text, so that its answer
      // names the field
      const x = Number(raw);
      return raw.trim() !== '' && Number.isFinite(x) ? x : raw;
    }
  }
}

/** The spec a kind's form values make: the base, then each shown field at its pointer. */
export function buildSpec(kind, values) {
  const def = KINDS[kind];
  const spec = structuredClone(def.base);
  for (const g of def.groups) {
    for (const f of g.fields) {
      if (f.showIf && !f.showIf(values)) continue;
      if (f.type === 'trace' && values[f.key] === 'synthetic') continue;
      setPointer(spec, f.key, fieldValue(f, values[f.key]));
    }
  }
  return spec;
}
