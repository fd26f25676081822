//! The `mammasim` command line: `serve`, `run <spec.json> --out DIR`, `phantom -o mesh.json`,
//! `mesh info | convert | compare`, `import niftysim`.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use mammasim::fe::mesh::generate::{breast_on_slab, BreastOnSlab};
use mammasim::fe::mesh::Mesh;
use mammasim::fe::solver::{Observer, Progress};
use mammasim::io::mesh_file::{read_mesh_file, write_mesh_file};
use mammasim::jobs::builtin::Builtins;
use mammasim::jobs::{JobSpec, Report, Resolver, RunError};
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(
    name = "mammasim",
    version,
    about = "Nonlinear finite-element simulation of the breast"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Start the HTTP service (SQLite in the data directory, workers in-process; or the API
    /// alone on a shared PostgreSQL store, its workers in `mammasim worker` processes).
    Serve {
        /// Configuration file (then MAMMASIM_* environment variables, then these flags).
        #[arg(long, default_value = "config/default.toml")]
        config: PathBuf,
        #[arg(long)]
        bind: Option<std::net::SocketAddr>,
        #[arg(long)]
        data_dir: Option<PathBuf>,
        /// The store (`postgres://...`, `sqlite://FILE`; default: SQLite in the data directory).
        #[arg(long)]
        database_url: Option<String>,
        /// Worker threads (default: the number of cores).
        #[arg(long, conflicts_with = "no_workers")]
        workers: Option<usize>,
        /// Serve the API only: jobs wait in the store for `mammasim worker` processes.
        #[arg(long)]
        no_workers: bool,
    },
    /// Run workers only: claim jobs from a shared store (PostgreSQL), run them, report
    /// progress and results there. Any number of these, on any number of hosts.
    Worker {
        /// Configuration file (then MAMMASIM_* environment variables, then these flags).
        #[arg(long, default_value = "config/default.toml")]
        config: PathBuf,
        /// The store (`postgres://...`); default: the configuration's `database_url`.
        #[arg(long)]
        database_url: Option<String>,
        /// Worker threads (default: the number of cores).
        #[arg(long)]
        workers: Option<usize>,
        /// Serve /healthz, /readyz and /metrics here (default: no port).
        #[arg(long)]
        health_bind: Option<std::net::SocketAddr>,
    },
    /// Apply the store's migrations and exit (`serve` and `worker` also apply them at start).
    Migrate {
        /// Configuration file (then MAMMASIM_* environment variables, then this flag).
        #[arg(long, default_value = "config/default.toml")]
        config: PathBuf,
        /// The store (`postgres://...`, `sqlite://FILE`; default: the configuration's, or
        /// SQLite in its data directory).
        #[arg(long)]
        database_url: Option<String>,
    },
    /// Run an experiment definition and write DIR/result.json and the job's artifacts (the
    /// files the service stores: deformed.vtu, residual.csv, ...).
    Run {
        spec: PathBuf,
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Worker threads for assembly and factorization (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Compile an experiment definition without running it: every field and every mesh,
    /// surface and trace it names is checked; prints what the compile found (nodes, tets,
    /// equations, the cost estimate, warnings) as the service stores it with the job.
    Check { spec: PathBuf },
    /// Write the built-in breast-on-slab phantom (format from the extension).
    Phantom {
        #[arg(long, short = 'o', default_value = "phantom.json")]
        out: PathBuf,
        /// Bra band, cm (65–100).
        #[arg(long, default_value_t = 80.0)]
        band: f64,
        /// Cup, A–E.
        #[arg(long, default_value_t = 'C')]
        cup: char,
        /// Ptosis, 0 (none) to 1.
        #[arg(long, default_value_t = 0.3)]
        ptosis: f64,
        /// Target edge length, mm.
        #[arg(long, default_value_t = 20.0)]
        edge_mm: f64,
        /// Write the one-breast test body (breast on a slab) with this many cells across
        /// instead of the torso.
        #[arg(long)]
        cells: Option<usize>,
    },
    /// Inspect, convert or compare meshes (.json, .msh, .vtu, .vtk, .inp; NiftySim .xml read).
    Mesh {
        #[command(subcommand)]
        command: MeshCommand,
    },
    /// Turn another solver's model into a mammasim experiment definition.
    Import {
        #[command(subcommand)]
        command: ImportCommand,
    },
}

#[derive(Subcommand)]
enum ImportCommand {
    /// A NiftySim XML model (nodes, tets, NH materials, fixed DOFs, gravity, contact plates)
    /// as a `compression` job with two rigid plates (a tracked point at the centroid).
    Niftysim {
        model: PathBuf,
        #[arg(long, short = 'o', default_value = "niftysim_compression.json")]
        out: PathBuf,
        /// The mesh path to write into the spec (relative to the spec's folder); default: the
        /// model file's absolute path.
        #[arg(long)]
        mesh_path: Option<String>,
        /// Initial load increments (adaptive afterwards).
        #[arg(long, default_value_t = 20)]
        steps: usize,
        /// The peer's compressed mesh (same nodes) to report the nodal distance to, as the
        /// spec should name it (e.g. volmesh3_compressed.vtk).
        #[arg(long)]
        reference: Option<String>,
    },
}

#[derive(Subcommand)]
enum MeshCommand {
    /// Counts, regions, sets, quality and volume.
    Info {
        file: PathBuf,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Convert between formats (chosen by the extensions).
    Convert { input: PathBuf, output: PathBuf },
    /// RMS and largest nodal distance between a result (a `deformed.vtu` with its
    /// `displacement` point array, or any mesh) and a reference mesh with the same nodes.
    Compare {
        result: PathBuf,
        reference: PathBuf,
        #[arg(long)]
        json: bool,
    },
}

/// Node positions of a mesh file, displaced by its `displacement` point array if it has one.
fn current_positions(path: &Path) -> Result<Vec<[f64; 3]>> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if ext == "vtu" || ext == "vtk" {
        let v = mammasim::io::vtk::read_vtk_file(path)
            .with_context(|| format!("reading {}", path.display()))?;
        let mut nodes = v.mesh.nodes.clone();
        if let Some((_, 3, u)) = v
            .point_data
            .iter()
            .find(|(n, c, _)| n == "displacement" && *c == 3)
        {
            for (i, p) in nodes.iter_mut().enumerate() {
                for (k, pk) in p.iter_mut().enumerate() {
                    *pk += u.get(3 * i + k).copied().unwrap_or(0.0);
                }
            }
        }
        return Ok(nodes);
    }
    Ok(read_mesh_file(path)
        .with_context(|| format!("reading {}", path.display()))?
        .nodes)
}

fn mesh_compare(result: &Path, reference: &Path, json: bool) -> Result<()> {
    let a = current_positions(result)?;
    let b = current_positions(reference)?;
    if a.len() != b.len() {
        bail!(
            "{} has {} nodes, {} has {}: not the same mesh",
            result.display(),
            a.len(),
            reference.display(),
            b.len()
        );
    }
    let d = mammasim::study::compression::nodal_distance(&a, &b);
    if json {
        println!("{}", serde_json::to_string_pretty(&d)?);
    } else {
        println!(
            "{} nodes: RMS distance {:.3} mm, largest {:.3} mm at node {} ({:?})",
            a.len(),
            d.rms_mm,
            d.max_mm,
            d.max_node,
            b[d.max_node]
        );
    }
    Ok(())
}

fn import_niftysim(
    model: &Path,
    out: &Path,
    mesh_path: Option<String>,
    steps: usize,
    reference: Option<String>,
) -> Result<()> {
    let m = mammasim::io::niftysim::read_niftysim_file(model)?;
    let mesh_path = match mesh_path {
        Some(p) => p,
        None => std::fs::canonicalize(model)
            .with_context(|| format!("resolving {}", model.display()))?
            .display()
            .to_string(),
    };
    let spec = mammasim::jobs::niftysim_import::compression_spec_from_niftysim(
        &m,
        &mesh_path,
        reference.as_deref(),
        steps,
    )?;
    let job = JobSpec::Compression(spec);
    std::fs::write(out, serde_json::to_string_pretty(&job)? + "\n")
        .with_context(|| format!("writing {}", out.display()))?;
    println!(
        "wrote {}: {} nodes, {} tets, {} materials, {} plates",
        out.display(),
        m.nodes.len(),
        m.tets.len(),
        m.element_sets.len(),
        m.plates.len()
    );
    Ok(())
}

fn mesh_info(file: &Path, json: bool) -> Result<()> {
    let mesh = read_mesh_file(file).with_context(|| format!("reading {}", file.display()))?;
    let info = mammasim::fe::mesh::MeshSummary::of(&mesh);
    if json {
        println!("{}", serde_json::to_string_pretty(&info)?);
        return Ok(());
    }
    println!("{}", file.display());
    println!("  nodes: {}", info.nodes);
    println!("  tets: {}", info.tets);
    println!("  volume: {:.2} mL", info.quality.volume_mm3 / 1000.0);
    println!("  regions: {}", info.regions.len());
    for r in &info.regions {
        println!("    {}: {} tets, {:.2} mL", r.name, r.tets, r.volume_ml);
    }
    for (k, n) in &info.node_sets {
        println!("  node set {k}: {n} nodes");
    }
    for (k, n) in &info.facet_sets {
        println!("  facet set {k}: {n} triangles");
    }
    for k in &info.landmarks {
        println!("  landmark {k}");
    }
    let q = &info.quality;
    println!(
        "  quality: dihedral {:.1}..{:.1} deg, aspect ratio max {:.2} mean {:.2}, edges {:.2}..{:.2} mm",
        q.min_dihedral_deg, q.max_dihedral_deg, q.max_aspect_ratio, q.mean_aspect_ratio, q.min_edge_mm, q.max_edge_mm
    );
    for w in &info.warnings {
        println!("  warning: {w}");
    }
    Ok(())
}

struct Bar(ProgressBar);

impl Observer for Bar {
    fn progress(&self, p: &Progress) {
        self.0.set_position((p.fraction * 1000.0) as u64);
        self.0.set_message(format!(
            "t = {:.3}  step {}  iter {}  residual {:.2e}",
            p.t, p.step, p.iteration, p.residual
        ));
    }
    fn increment_converged(&self, t: f64, _state: &[f64]) {
        self.0.set_position((t * 1000.0) as u64);
    }
}

fn phantom(cells: usize) -> Mesh {
    let p = BreastOnSlab::default();
    let k = cells.max(2);
    breast_on_slab(&BreastOnSlab {
        n: k,
        n_slab: (k / 5).max(1),
        n_breast: (k / 2).max(1),
        ..p
    })
}

/// The spec at `spec_path`, compiled with files relative to its folder.
fn compile(spec_path: &Path, builtins: &Builtins) -> Result<mammasim::jobs::Plan> {
    let text = std::fs::read_to_string(spec_path)
        .with_context(|| format!("reading {}", spec_path.display()))?;
    let job = JobSpec::from_json(text.as_bytes()).with_context(|| {
        format!(
            "{} is not a valid experiment definition",
            spec_path.display()
        )
    })?;
    let dir = spec_path.parent().unwrap_or(Path::new("."));
    job.compile(&Resolver::files(builtins, dir))
        .with_context(|| {
            format!(
                "{} is not a valid experiment definition",
                spec_path.display()
            )
        })
}

/// `check`: the compiled plan's facts as JSON.
fn check(spec_path: &Path) -> Result<()> {
    let plan = compile(spec_path, &Builtins::new())?;
    println!("{}", serde_json::to_string_pretty(plan.facts())?);
    Ok(())
}

/// `run`: compiles the spec (its files relative to the spec's folder), runs the plan with a
/// progress bar, and writes DIR/result.json and the job's artifacts, the same files the
/// service stores.
fn run(spec_path: &Path, out: &Path) -> Result<()> {
    let plan = compile(spec_path, &Builtins::new())?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;

    let bar = ProgressBar::new(1000);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {percent:>3}% {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let observer = Bar(bar);
    let result = plan.run(&observer);
    observer.0.finish_and_clear();
    let write = |name: &str, bytes: &[u8]| -> Result<String> {
        let path = out.join(name);
        std::fs::write(&path, bytes).with_context(|| format!("writing {}", path.display()))?;
        Ok(path.display().to_string())
    };
    let output = match result {
        Ok(output) => output,
        Err(RunError::OverBudget { message, partial }) => {
            for a in &partial {
                eprintln!("wrote the partial state to {}", write(a.name, &a.bytes)?);
            }
            bail!("{message}");
        }
        Err(e) => return Err(e.into()),
    };
    let mut written = vec![write(
        "result.json",
        output.result_json_pretty()?.as_bytes(),
    )?];
    for a in &output.artifacts {
        written.push(write(a.name, &a.bytes)?);
    }
    summarize(&output.report);
    println!("wrote {}", written.join(", "));
    Ok(())
}

/// A few lines of the report on the terminal.
fn summarize(report: &Report) {
    match report {
        Report::Static(r) => {
            println!(
                "converged: {} tets, {} increments, {} Newton iterations, max displacement {:.3} mm, {:.2} s",
                r.tets, r.increments, r.newton_iterations, r.max_displacement_mm, r.wall_s
            );
            for (name, l) in &r.landmarks {
                println!(
                    "  {name}: displacement [{:.3}, {:.3}, {:.3}] mm",
                    l.displacement_mm[0], l.displacement_mm[1], l.displacement_mm[2]
                );
            }
        }
        Report::Compression(r) => {
            let l = &r.lesion;
            println!(
                "converged: lesion model {}, {} tets ({} for the lesion), {} increments, {:.1} s",
                r.lesion_model,
                r.total_elements,
                r.lesion_elements,
                r.solve.increments,
                r.solve.wall_s
            );
            println!(
                "  lesion centroid [{:.2}, {:.2}, {:.2}] -> [{:.2}, {:.2}, {:.2}] mm, travel {:.2} mm",
                l.centroid_before_mm[0],
                l.centroid_before_mm[1],
                l.centroid_before_mm[2],
                l.centroid_after_mm[0],
                l.centroid_after_mm[1],
                l.centroid_after_mm[2],
                l.displacement_magnitude_mm
            );
            if let Some(e) = &r.centroid_error {
                println!("  centroid error {:.2} mm", e.magnitude_mm);
            }
            if let Some(f) = &r.target_fit {
                println!(
                    "  target surface RMS {:.3} mm (max {:.3})",
                    f.rms_mm, f.max_mm
                );
            }
            println!("  smallest J {:.3}", r.solve.min_jacobian);
        }
        Report::Calibrate(r) => {
            println!("calibrated: alpha = {}", r.calibration.best_alpha);
            println!("  wall time {:.1} s", r.calibration.timings.total_s);
        }
        Report::Dynamic(r) => println!("dynamic: {:.1} s", r.wall_s),
        Report::Implant(r) => {
            println!(
                "implant: {} increments, {} Newton iterations, {:.1} s",
                r.solve.increments, r.solve.newton_iterations, r.solve.wall_s
            );
            for p in &r.pockets {
                println!(
                    "  {}: {:.3} kPa holds {:.1} mL (target {:.1} mL)",
                    p.name, p.pressure_kpa, p.volume_ml, p.target_ml
                );
            }
        }
        Report::BraFit(r) => {
            let p = &r.max_pressure;
            println!(
                "bra fit converged: {} increments, {} Newton iterations, {:.1} s",
                r.increments, r.newton_iterations, r.seconds
            );
            println!(
                "  max pressure {:.2} kPa under the {} at [{:.0}, {:.0}, {:.0}] mm",
                p.pressure_kpa, p.component, p.position_mm[0], p.position_mm[1], p.position_mm[2]
            );
            for (name, c) in &r.components {
                println!(
                    "  {name}: contact {:.1} cm^2, max {:.2} kPa, {:.2} N",
                    c.contact_area_cm2, c.max_pressure_kpa, c.normal_force_n
                );
            }
            for (name, w) in &r.wires {
                println!(
                    "  {name}: tension up to {:.2} N, compression up to {:.2} N, moment up to {:.1} N mm",
                    w.max_tension_n, w.max_compression_n, w.max_moment_n_mm
                );
            }
            let b = &r.bust;
            println!(
                "  uplift {:.1} / {:.1} mm (left / right), nipple distance {:.1} mm ({:.1} without)",
                b.uplift_mm[0], b.uplift_mm[1], b.nipple_distance_mm, b.nipple_distance_without_bra_mm
            );
        }
    }
}

fn serve(settings: mammasim::api::config::Settings, no_workers: bool) -> Result<()> {
    if settings.api_keys.is_empty() {
        tracing::warn!(
            "no api_keys configured: serving loopback only, every client is the anonymous tenant"
        );
    }
    let mut config = settings.server_config();
    if no_workers {
        config.workers = 0;
    }
    run_process(config, settings.shutdown_grace_s)
}

/// `mammasim worker`: the workers of `serve` without its API, on a store other processes
/// share.
fn worker(
    settings: mammasim::api::config::Settings,
    health_bind: Option<std::net::SocketAddr>,
) -> Result<()> {
    let mut config = settings.server_config();
    match health_bind {
        Some(addr) => {
            config.bind = addr;
            config.serves = mammasim::api::Serves::Health;
        }
        None => config.serves = mammasim::api::Serves::Nothing,
    }
    if config.database_url.is_none() {
        tracing::warn!(
            "no database_url: this worker serves the SQLite file in {}",
            config.data_dir.display()
        );
    }
    run_process(config, settings.shutdown_grace_s)
}

/// Runs a service process until SIGINT or SIGTERM, then stops it with the grace period.
fn run_process(config: mammasim::api::Config, grace_s: u64) -> Result<()> {
    let grace = std::time::Duration::from_secs(grace_s);
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    rt.block_on(async move {
        let running = mammasim::api::start(config).await?;
        match running.addr {
            Some(addr) => println!("mammasim listening on http://{addr}"),
            None => println!("mammasim worker running"),
        }
        shutdown_signal().await;
        tracing::info!(
            grace_s = grace.as_secs(),
            "shutting down: running jobs get the grace period, then go back to the queue"
        );
        running.stop_with_grace(grace).await;
        Ok(())
    })
}

async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        if let Ok(mut s) = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        {
            s.recv().await;
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {},
        _ = term => {},
    }
}

fn mesh_command(command: MeshCommand) -> Result<()> {
    match command {
        MeshCommand::Info { file, json } => mesh_info(&file, json),
        MeshCommand::Compare {
            result,
            reference,
            json,
        } => mesh_compare(&result, &reference, json),
        MeshCommand::Convert { input, output } => {
            let mesh =
                read_mesh_file(&input).with_context(|| format!("reading {}", input.display()))?;
            write_mesh_file(&output, &mesh)?;
            println!(
                "wrote {} ({} nodes, {} tets)",
                output.display(),
                mesh.n_nodes(),
                mesh.n_tets()
            );
            Ok(())
        }
    }
}

fn init_logging(json: bool) {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    // colours only on a terminal: a log written to a file or a pipe (systemd, `2> log`)
    // stays plain text; NO_COLOR turns them off on a terminal too
    use std::io::IsTerminal;
    let colour = std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none();
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(colour)
        .with_writer(std::io::stderr);
    if json {
        builder.json().init();
    } else {
        builder.init();
    }
}

/// The service settings of `config` (then `MAMMASIM_*`), changed by the command's flags
/// (`flags`), checked; logging started in their format.
fn settings(
    config: &std::path::Path,
    flags: impl FnOnce(&mut mammasim::api::config::Settings),
) -> Result<mammasim::api::config::Settings> {
    let mut settings = mammasim::api::config::Settings::load(config)?;
    flags(&mut settings);
    settings.check()?;
    init_logging(settings.log_format == "json");
    Ok(settings)
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Serve {
            config,
            bind,
            data_dir,
            database_url,
            workers,
            no_workers,
        } => {
            let settings = settings(&config, |s| {
                if let Some(b) = bind {
                    s.bind = b;
                }
                if let Some(d) = data_dir {
                    s.data_dir = d;
                }
                if database_url.is_some() {
                    s.database_url = database_url;
                }
                if let Some(w) = workers {
                    s.workers = w;
                }
            })?;
            serve(settings, no_workers)
        }
        Command::Worker {
            config,
            database_url,
            workers,
            health_bind,
        } => {
            let settings = settings(&config, |s| {
                if database_url.is_some() {
                    s.database_url = database_url;
                }
                if let Some(w) = workers {
                    s.workers = w;
                }
            })?;
            worker(settings, health_bind)
        }
        Command::Migrate {
            config,
            database_url,
        } => {
            let settings = settings(&config, |s| {
                if database_url.is_some() {
                    s.database_url = database_url;
                }
            })?;
            let url = settings.database_url.clone().unwrap_or_else(|| {
                mammasim::store::sqlite_url(&settings.data_dir.join("mammasim.db"))
            });
            if url.starts_with("sqlite:") {
                std::fs::create_dir_all(&settings.data_dir)?;
            }
            let rt = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()?;
            let applied = rt.block_on(mammasim::store::Store::migrate(&url))?;
            println!("{applied} migrations applied");
            Ok(())
        }
        Command::Run { spec, out, threads } => {
            init_logging(false);
            if let Some(n) = threads {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build_global()?;
            }
            run(&spec, &out)
        }
        Command::Check { spec } => {
            init_logging(false);
            check(&spec)
        }
        Command::Mesh { command } => {
            init_logging(false);
            mesh_command(command)
        }
        Command::Import { command } => {
            init_logging(false);
            match command {
                ImportCommand::Niftysim {
                    model,
                    out,
                    mesh_path,
                    steps,
                    reference,
                } => import_niftysim(&model, &out, mesh_path, steps, reference),
            }
        }
        Command::Phantom {
            out,
            band,
            cup,
            ptosis,
            edge_mm,
            cells,
        } => {
            let mesh = match cells {
                Some(c) => phantom(c),
                None => mammasim::fe::mesh::generate::TorsoPhantom {
                    band_cm: band,
                    cup: cup.to_ascii_uppercase(),
                    ptosis,
                    edge_mm,
                }
                .mesh()?,
            };
            write_mesh_file(&out, &mesh)?;
            println!(
                "wrote {} ({} nodes, {} tets)",
                out.display(),
                mesh.n_nodes(),
                mesh.n_tets()
            );
            Ok(())
        }
    }
}
