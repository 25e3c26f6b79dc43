//! The `stardec` command line: a thin shell over the library (parse arguments, call the
//! library, write files, print). Errors go to standard error with a non-zero exit status.

use clap::{Args, Parser, Subcommand, ValueEnum};
use stardec::io::{self, Input};
use stardec::mesh::validate;
use stardec::output::{self, OutputOptions};
use stardec::pipeline::{self, GuardMethod, RunOptions, Stage};
use stardec::progress::Progress;
use stardec::report::UpAxis;
use stardec::{check, param, shapes, skeleton, tetrahedralize, Error, Result};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "stardec",
    version,
    about = "Exact guarding, certified star decomposition and bijective ball maps of 3D solids"
)]
struct Cli {
    /// Do not draw progress bars (they are drawn only on a terminal anyway).
    #[arg(long, global = true)]
    quiet: bool,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, global = true)]
    threads: Option<usize>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Counts, genus, volume, bounding box and the validation verdict of a mesh file.
    Info {
        file: PathBuf,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Convert between formats (by extension). A tet mesh written to a surface format
    /// writes its boundary surface.
    Convert { input: PathBuf, output: PathBuf },
    /// Tetrahedralize a closed surface with TetGen (input boundary preserved exactly).
    Tetrahedralize {
        input: PathBuf,
        #[arg(short, long)]
        output: PathBuf,
        #[command(flatten)]
        tet: TetArgs,
    },
    /// Run every stage on a solid and write a result directory (result.json, parts.mesh,
    /// parts.vtu, param/, report.html, preview.png). IN is a mesh file or `builtin:NAME`
    /// (e.g. builtin:torus-cone, builtin:comb-4, builtin:cube).
    Run {
        input: String,
        #[arg(short, long)]
        output: PathBuf,
        #[command(flatten)]
        pipe: PipelineArgs,
        /// Stop after this stage.
        #[arg(long, value_enum)]
        until: Option<Stage>,
    },
    /// Run the whole pipeline on the built-in torus-cone and write the results to DIR.
    Demo {
        #[arg(short, long, default_value = "stardec-demo")]
        output: PathBuf,
        /// Grid resolution of the built-in torus-cone.
        #[arg(long, default_value_t = 40)]
        resolution: u32,
        #[command(flatten)]
        pipe: PipelineArgs,
    },
    /// Guard a solid: skeleton, candidates, exact visibility, guards (result.json).
    Guard {
        input: String,
        #[arg(short, long)]
        output: PathBuf,
        /// greedy, ilp, hilp (or auto: ILP with a time limit, HILP if not proven).
        #[arg(long, value_enum, ignore_case = true, default_value_t = defaults().guard_method)]
        method: GuardMethod,
        #[command(flatten)]
        pipe: PipelineArgs,
    },
    /// Guard and star-decompose a solid (result.json, parts.mesh, parts.vtu).
    Decompose {
        input: String,
        #[arg(short, long)]
        output: PathBuf,
        #[command(flatten)]
        pipe: PipelineArgs,
    },
    /// Map every part of a result directory (from `decompose`) onto the unit ball.
    Param {
        /// A result directory holding parts.mesh and result.json.
        dir: PathBuf,
    },
    /// Re-verify a result directory from its files alone: every part's star certificate
    /// and every ball map.
    Check {
        dir: PathBuf,
        /// Print the verdicts as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Run the pipeline over many models (a directory or a list file), one result
    /// directory and one JSON line each; resumable, shardable, failures isolated. Exit
    /// status 0 when every model succeeded, 2 when some failed, 1 on a batch-level error.
    Batch {
        /// A directory of mesh files, or a text file listing one path per line.
        source: PathBuf,
        #[arg(short, long)]
        output: PathBuf,
        /// Models processed at the same time.
        #[arg(long, default_value_t = 1)]
        jobs: usize,
        /// Process only shard I of N (0 <= I < N): models whose index is I modulo N.
        #[arg(long, default_value = "0/1")]
        shard: String,
        #[command(flatten)]
        pipe: PipelineArgs,
    },
    /// Write the curve skeleton of a solid as OBJ polylines.
    Skeleton {
        input: String,
        #[arg(short, long)]
        output: PathBuf,
        /// Also write the guard candidates' graph to this OBJ file.
        #[arg(long)]
        candidates: Option<PathBuf>,
    },
}

/// The library's defaults, which the options below start from.
fn defaults() -> RunOptions {
    RunOptions::default()
}

/// Where guard candidates come from (`--candidates`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum CandidatesArg {
    /// Skeleton nodes and samples along skeleton edges.
    Skeleton,
    /// Interior vertices of the tet mesh.
    TetVertices,
    /// Both of the above.
    Both,
    /// The skeleton's, then interior points priced in by column generation.
    Generated,
}

impl CandidatesArg {
    /// The choice that `opts` makes.
    fn of(opts: &RunOptions) -> CandidatesArg {
        match (opts.column_generation.is_some(), opts.candidates.source) {
            (true, _) => CandidatesArg::Generated,
            (false, skeleton::CandidateSource::Skeleton) => CandidatesArg::Skeleton,
            (false, skeleton::CandidateSource::TetVertices) => CandidatesArg::TetVertices,
            (false, skeleton::CandidateSource::Both) => CandidatesArg::Both,
        }
    }
}

/// Options of the pipeline stages shared by run, demo, guard and decompose.
#[derive(Args, Clone, Debug)]
struct PipelineArgs {
    #[command(flatten)]
    tet: TetArgs,
    /// Guard method: auto (exact ILP within the time limit, HILP as fallback), greedy, ilp,
    /// hilp.
    #[arg(long, value_enum, ignore_case = true, default_value_t = defaults().guard_method)]
    guard_method: GuardMethod,
    /// Time limit for the exact guard solver, in seconds.
    #[arg(long, default_value_t = defaults().guard.time_limit.unwrap_or_default())]
    time_limit: f64,
    /// Guard candidates: generated (default: the skeleton's, then interior points priced in
    /// by column generation over the LP's duals), or a fixed set only: skeleton, tet-vertices
    /// or both.
    #[arg(long, value_enum, default_value_t = CandidatesArg::of(&defaults()))]
    candidates: CandidatesArg,
    /// Wanted number of skeleton candidates.
    #[arg(long, default_value_t = defaults().candidates.target_count)]
    candidate_count: usize,
    /// Decomposition: recentring steps after the first growth (guards move to their part's
    /// kernel centre and everything regrows while fewer tets are left over).
    #[arg(long, default_value_t = defaults().decompose.recentre_rounds)]
    recentre_rounds: usize,
    /// Decomposition: recentring steps after each global round's growth; 0 cuts the
    /// decomposition time by about a third for somewhat more parts.
    #[arg(long, default_value_t = defaults().decompose.recentre_later_rounds)]
    recentre_later_rounds: usize,
    /// Decomposition: recentring moves each guard to its part's Chebyshev kernel centre only,
    /// not to the kernel point that clears the most back-facing boundary faces blocking it;
    /// more parts on most shared models, though fewer on some.
    #[arg(long)]
    no_unblock: bool,
    /// Decomposition: do not offer leftover tets to the parts around them (whole or split
    /// 1 → 4 among them) before they get guards of their own; gives more small parts.
    #[arg(long)]
    no_absorb: bool,
    /// Decomposition: do not dissolve small parts by relabelling a window of their
    /// neighbours' tets around them (a labelling search with a 0/1 program as fallback,
    /// exactly verified); gives more parts.
    #[arg(long)]
    no_relabel: bool,
    /// Decomposition: seed the first growth with the fewest candidates whose reaches (what
    /// each could take alone, exactly) cover the tets, found by the exact set cover; the
    /// candidates are the guards and interior points of this many tets spread over the mesh
    /// (e.g. 2000: fewer parts on some solids, more on others, at several times the
    /// decomposition's time). 0 (default) seeds with the guards, as the paper does.
    #[arg(long, default_value_t = defaults().decompose.seed_candidates)]
    seed_candidates: usize,
    /// Decomposition (experimental, hidden: more parts than without on the shared inputs
    /// so far, see issue 20's notes): first cut the tets along the shadow planes of every
    /// guard, then decompose the cut mesh; parts.mesh then carries the cut tets.
    #[arg(long, hide = true)]
    shadow_cut: bool,
    /// With --shadow-cut: stop cutting once the mesh has this many times the input's tets.
    #[arg(long, default_value_t = defaults().decompose.max_tet_growth, hide = true)]
    max_tet_growth: f64,
    /// Decomposition: never cut or re-mesh tets (by default a small part that cannot be
    /// dissolved otherwise is cut, with the tets around it, along planes separating its
    /// neighbours' witnesses, or re-meshed as a cone from a point of its kernel). Guards are
    /// still inserted as vertices and leftover tets may still be split at a point; parent.txt
    /// then maps every output tet to its input tet (no -1 lines).
    #[arg(long)]
    keep_mesh: bool,
    /// Write OUT/visibility.mtx (rows: tet-mesh vertices, columns: candidates).
    #[arg(long)]
    export_visibility: bool,
    /// Do not write report.html.
    #[arg(long)]
    no_html: bool,
    /// Do not write preview.png.
    #[arg(long)]
    no_png: bool,
    /// Up axis of the report camera.
    #[arg(long, value_enum, ignore_case = true, default_value_t = OutputOptions::default().up)]
    up: UpAxis,
    /// Print a machine-readable summary (JSON) on standard output.
    #[arg(long)]
    json: bool,
}

/// Tetrahedralization options shared by the commands that mesh surfaces.
#[derive(Args, Clone, Debug)]
struct TetArgs {
    /// Maximal radius-edge ratio of a tet (TetGen -q); 0 disables quality refinement.
    #[arg(long, default_value_t = tetrahedralize::Options::default().radius_edge_ratio.unwrap_or(0.0))]
    radius_edge_ratio: f64,
    /// Maximal tet volume as a fraction of the solid's volume.
    #[arg(long, conflicts_with = "max_volume")]
    max_volume_fraction: Option<f64>,
    /// Maximal tet volume in absolute units.
    #[arg(long)]
    max_volume: Option<f64>,
    /// Let TetGen split boundary triangles (by default the input surface is kept exactly).
    #[arg(long)]
    no_preserve_boundary: bool,
}

impl TetArgs {
    fn options(&self) -> tetrahedralize::Options {
        let mut o = tetrahedralize::Options {
            preserve_boundary: !self.no_preserve_boundary,
            radius_edge_ratio: (self.radius_edge_ratio > 0.0).then_some(self.radius_edge_ratio),
            ..Default::default()
        };
        if let Some(a) = self.max_volume {
            o.max_volume = tetrahedralize::MaxVolume::Absolute(a);
        } else if let Some(f) = self.max_volume_fraction {
            o.max_volume = tetrahedralize::MaxVolume::FractionOfSolid(f);
        }
        o
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Some(n) = cli.threads {
        if n == 0 {
            eprintln!("error: --threads must be at least 1");
            return ExitCode::FAILURE;
        }
        if let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
        {
            eprintln!("error: cannot set up {n} threads: {e}");
            return ExitCode::FAILURE;
        }
    }
    let progress = Progress::for_terminal(cli.quiet);
    let result = match cli.command {
        Command::Info { file, json } => info(&file, json),
        Command::Convert { input, output } => convert(&input, &output),
        Command::Tetrahedralize { input, output, tet } => {
            tetrahedralize_cmd(&input, &output, &tet, &progress)
        }
        Command::Run {
            input,
            output,
            pipe,
            until,
        } => run_cmd(&input, &output, &pipe, until, None, &progress),
        Command::Demo {
            output,
            resolution,
            pipe,
        } => demo(&output, resolution, &pipe, &progress),
        Command::Guard {
            input,
            output,
            method,
            pipe,
        } => run_cmd(
            &input,
            &output,
            &pipe,
            Some(Stage::Guard),
            Some(method),
            &progress,
        ),
        Command::Decompose {
            input,
            output,
            pipe,
        } => run_cmd(
            &input,
            &output,
            &pipe,
            Some(Stage::Decompose),
            None,
            &progress,
        ),
        Command::Param { dir } => param_cmd(&dir, &progress),
        Command::Check { dir, json } => check_cmd(&dir, json),
        Command::Skeleton {
            input,
            output,
            candidates,
        } => skeleton_cmd(&input, &output, candidates.as_deref(), &progress),
        Command::Batch {
            source,
            output,
            jobs,
            shard,
            pipe,
        } => batch_cmd(&source, &output, jobs, &shard, &pipe),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn warn_all(warnings: &[String]) {
    for w in warnings {
        eprintln!("warning: {w}");
    }
}

fn fmt_bbox(b: &stardec::math::Aabb) -> String {
    format!(
        "[{:.6}, {:.6}, {:.6}] .. [{:.6}, {:.6}, {:.6}]",
        b.min[0], b.min[1], b.min[2], b.max[0], b.max[1], b.max[2]
    )
}

/// `stardec info`: exits 0 when the file is a valid solid, 1 otherwise (after printing what
/// was learnt).
fn info(path: &Path, json: bool) -> Result<ExitCode> {
    let input = io::read(path)?;
    let mut out = serde_json::Map::new();
    out.insert("file".into(), path.display().to_string().into());
    let verdict: std::result::Result<Vec<String>, Error> = match input {
        Input::Surface(mut s) => {
            out.insert("kind".into(), "surface".into());
            out.insert("vertices".into(), s.positions.len().into());
            out.insert("triangles".into(), s.triangles.len().into());
            out.insert("bbox".into(), fmt_bbox(&s.bbox()).into());
            match validate::surface(&mut s) {
                Ok(r) => {
                    out.insert("shells".into(), r.shells.len().into());
                    out.insert("solids".into(), r.solids.into());
                    out.insert("cavities".into(), r.cavities.into());
                    out.insert("genus".into(), r.genus.into());
                    out.insert("volume".into(), r.volume.into());
                    out.insert("area".into(), r.area.into());
                    Ok(r.warnings)
                }
                Err(e) => Err(e.with_path(path)),
            }
        }
        Input::Tets(mut m) => {
            out.insert("kind".into(), "tet mesh".into());
            out.insert("vertices".into(), m.positions.len().into());
            out.insert("tets".into(), m.tets.len().into());
            out.insert("bbox".into(), fmt_bbox(&m.bbox()).into());
            match validate::tet_mesh(&mut m) {
                Ok(r) => {
                    out.insert("boundary_vertices".into(), r.boundary_vertices.into());
                    out.insert("interior_vertices".into(), r.interior_vertices.into());
                    out.insert("boundary_triangles".into(), r.boundary_triangles.into());
                    out.insert("boundary_shells".into(), r.boundary_shells.into());
                    out.insert(
                        "genus".into(),
                        serde_json::to_value(&r.boundary_genus).unwrap_or_default(),
                    );
                    out.insert("volume".into(), r.volume.into());
                    Ok(r.warnings)
                }
                Err(e) => Err(e.with_path(path)),
            }
        }
    };
    let (ok, verdict_text) = match &verdict {
        Ok(w) => {
            out.insert("warnings".into(), w.clone().into());
            (true, "valid".to_string())
        }
        Err(e) => (false, format!("INVALID: {e}")),
    };
    out.insert("valid".into(), ok.into());
    out.insert("verdict".into(), verdict_text.clone().into());
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&out).unwrap_or_else(|_| "{}".into())
        );
    } else {
        for (k, v) in &out {
            if k == "verdict" || k == "valid" {
                continue;
            }
            match v {
                serde_json::Value::String(s) => println!("{k:>20}: {s}"),
                serde_json::Value::Array(a) if a.is_empty() => {}
                other => println!("{k:>20}: {other}"),
            }
        }
        println!("{:>20}: {verdict_text}", "verdict");
    }
    Ok(if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

fn convert(input: &Path, output: &Path) -> Result<ExitCode> {
    let out_fmt = io::Format::of_path(output)?;
    match io::read(input)? {
        Input::Surface(s) => {
            if out_fmt.holds_tets() {
                return Err(Error::Format {
                    path: output.to_path_buf(),
                    message: format!(
                        "{} is a surface; use `stardec tetrahedralize` to make a tet mesh",
                        input.display()
                    ),
                });
            }
            io::write_surface(output, &s)?;
        }
        Input::Tets(m) => {
            if out_fmt.holds_tets() {
                io::write_tet_mesh(output, &m)?;
            } else {
                let adj = m.adjacency().map_err(|e| e.with_path(input))?;
                io::write_surface(output, &m.boundary(&adj).surface)?;
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn tetrahedralize_cmd(
    input: &Path,
    output: &Path,
    tet: &TetArgs,
    progress: &Progress,
) -> Result<ExitCode> {
    let out_fmt = io::Format::of_path(output)?;
    if !out_fmt.holds_tets() {
        return Err(Error::Format {
            path: output.to_path_buf(),
            message: "the output of tetrahedralize must be a tet-mesh format".into(),
        });
    }
    let input_data = io::read(input)?;
    if matches!(input_data, Input::Tets(_)) {
        return Err(Error::Format {
            path: input.to_path_buf(),
            message: "is already a tet mesh".into(),
        });
    }
    let p = pipeline::prepare_with_progress(input_data, &tet.options(), progress)
        .map_err(|e| e.with_path(input))?;
    warn_all(&p.warnings);
    io::write_tet_mesh(output, &p.mesh)?;
    eprintln!(
        "{}: {} vertices ({} on the boundary), {} tets, volume {:.6} ({:.2} s)",
        output.display(),
        p.mesh.positions.len(),
        p.tet_report.boundary_vertices,
        p.mesh.tets.len(),
        p.tet_report.volume,
        p.seconds_tetrahedralize
    );
    Ok(ExitCode::SUCCESS)
}

fn run_options(
    pipe: &PipelineArgs,
    method: Option<GuardMethod>,
) -> Result<(RunOptions, OutputOptions)> {
    let mut o = RunOptions {
        tetrahedralize: pipe.tet.options(),
        guard_method: method.unwrap_or(pipe.guard_method),
        ..defaults()
    };
    if !(pipe.time_limit.is_finite() && pipe.time_limit > 0.0) {
        return Err(Error::Option(format!(
            "--time-limit must be a positive number of seconds, got {}",
            pipe.time_limit
        )));
    }
    o.guard.time_limit = Some(pipe.time_limit);
    o.decompose.recentre_rounds = pipe.recentre_rounds;
    o.decompose.recentre_later_rounds = pipe.recentre_later_rounds;
    o.decompose.unblock = !pipe.no_unblock;
    o.decompose.absorb = !pipe.no_absorb;
    o.decompose.relabel = !pipe.no_relabel;
    o.decompose.seed_candidates = pipe.seed_candidates;
    o.decompose.shadow_cut = pipe.shadow_cut;
    o.decompose.max_tet_growth = pipe.max_tet_growth;
    o.decompose.interface_cuts = !pipe.keep_mesh;
    o.decompose.cone_cells = !pipe.keep_mesh;
    o.column_generation =
        (pipe.candidates == CandidatesArg::Generated).then(stardec::guard::ColgenOptions::default);
    o.candidates.source = match pipe.candidates {
        CandidatesArg::Generated | CandidatesArg::Skeleton => skeleton::CandidateSource::Skeleton,
        CandidatesArg::TetVertices => skeleton::CandidateSource::TetVertices,
        CandidatesArg::Both => skeleton::CandidateSource::Both,
    };
    o.candidates.target_count = pipe.candidate_count;
    let out = OutputOptions {
        export_visibility: pipe.export_visibility,
        html: !pipe.no_html,
        png: !pipe.no_png,
        up: pipe.up,
        ..Default::default()
    };
    Ok((o, out))
}

fn run_cmd(
    input: &str,
    output: &Path,
    pipe: &PipelineArgs,
    until: Option<Stage>,
    method: Option<GuardMethod>,
    progress: &Progress,
) -> Result<ExitCode> {
    let (mut opts, mut out_opts) = run_options(pipe, method)?;
    opts.until = until;
    let (data, name) = pipeline::load_input(input)?;
    out_opts.input_name = name;
    let run = pipeline::run(data, &opts, progress).map_err(|e| e.with_path(input))?;
    warn_all(&run.prepared.warnings);
    let files = output::write_run(output, &run, &out_opts)?;
    print_summary(&run, output, &files, pipe.json, &out_opts);
    Ok(verdict_code(&run))
}

/// Non-zero when something that ran did not verify (an uncertified part, a ball map with
/// an inverted tet): the files are written so the user can look, but scripts see failure.
fn verdict_code(run: &pipeline::Run) -> ExitCode {
    let parts_ok = run
        .decomposition
        .as_ref()
        .map_or(true, |d| d.parts.iter().all(|p| p.certificate.certified));
    let maps_ok = run
        .ball_maps
        .as_ref()
        .map_or(true, |m| m.iter().all(|p| p.map.success));
    if parts_ok && maps_ok {
        ExitCode::SUCCESS
    } else {
        eprintln!("error: verification failed (see result.json)");
        ExitCode::FAILURE
    }
}

fn print_summary(
    run: &pipeline::Run,
    dir: &Path,
    files: &[PathBuf],
    json: bool,
    out_opts: &OutputOptions,
) {
    if json {
        let mut v = output::result_json(run, out_opts);
        // The summary on stdout is for scripts: drop the bulky arrays.
        if let Some(m) = v.as_object_mut() {
            for k in ["candidates", "candidate_provenance", "skeleton"] {
                m.remove(k);
            }
            m.insert("output".into(), dir.display().to_string().into());
            m.insert("timings".into(), output::timings_json(run));
        }
        println!(
            "{}",
            serde_json::to_string_pretty(&v).unwrap_or_else(|_| "{}".into())
        );
        return;
    }
    let rows = output::summary_rows(run);
    let w = rows.iter().map(|(k, _)| k.len()).max().unwrap_or(0);
    eprintln!();
    for (k, v) in rows {
        eprintln!("  {k:>w$}  {v}");
    }
    eprintln!();
    eprintln!("  wrote {} files to {}/", files.len(), dir.display());
    for f in files {
        if matches!(
            f.to_str(),
            Some("report.html" | "preview.png" | "result.json" | "parts.vtu")
        ) {
            eprintln!("    {}", dir.join(f).display());
        }
    }
}

fn demo(
    output: &Path,
    resolution: u32,
    pipe: &PipelineArgs,
    progress: &Progress,
) -> Result<ExitCode> {
    let (opts, mut out_opts) = run_options(pipe, None)?;
    let shape = shapes::by_name("torus-cone", resolution)?;
    out_opts.input_name = format!("builtin:torus-cone@{resolution}");
    out_opts.up = UpAxis::Z;
    eprintln!(
        "stardec demo: the built-in torus-cone ({} triangles), every stage",
        shape.surface.triangles.len()
    );
    let run = pipeline::run(Input::Surface(shape.surface), &opts, progress)?;
    warn_all(&run.prepared.warnings);
    let files = output::write_run(output, &run, &out_opts)?;
    print_summary(&run, output, &files, pipe.json, &out_opts);
    if !pipe.json {
        eprintln!(
            "  open {} in a browser, or look at {}",
            output.join("report.html").display(),
            output.join("preview.png").display()
        );
    }
    Ok(verdict_code(&run))
}

fn param_cmd(dir: &Path, progress: &Progress) -> Result<ExitCode> {
    let rep = output::param_dir(dir, &param::Options::default(), progress)?;
    eprintln!(
        "param: {} of {} parts mapped bijectively onto the ball in {:.2} s; wrote {}/",
        rep.bijective,
        rep.parts,
        rep.seconds,
        dir.join("param").display()
    );
    Ok(if rep.bijective == rep.parts {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

fn check_cmd(dir: &Path, json: bool) -> Result<ExitCode> {
    let report = check::check_dir(dir)?;
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report).unwrap_or_default()
        );
    } else {
        for c in &report.parts {
            println!(
                "part {:>3}: {:>7} tets, {:>6} boundary faces checked: {}{}",
                c.part,
                c.tets,
                c.faces_checked,
                if c.certified {
                    if c.strict {
                        "star-shaped, guard strictly inside the kernel"
                    } else {
                        "star-shaped (guard on a face plane)"
                    }
                } else {
                    "NOT star-shaped w.r.t. its guard"
                },
                match c.centre_strict {
                    Some(true) => "; centre strictly inside",
                    Some(false) => "; centre NOT strictly inside",
                    None => "",
                }
            );
        }
        for b in &report.ball_maps {
            let rep = &b.report;
            println!(
                "ball {:>3}: {:>7} tets: {}; inverted {}, flat {}, sphere error {:.1e}, max radius {:.12}{}",
                b.part,
                rep.tets,
                if rep.ok { "bijective (verified)" } else { "FAILED" },
                rep.inverted,
                rep.flat,
                rep.sphere_error,
                rep.max_radius,
                if rep.problems.is_empty() {
                    String::new()
                } else {
                    format!("; {}", rep.problems.join("; "))
                }
            );
        }
        println!(
            "{}: {}",
            dir.display(),
            if report.ok {
                "every check passed"
            } else {
                "CHECK FAILED"
            }
        );
    }
    Ok(if report.ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

fn skeleton_cmd(
    input: &str,
    output: &Path,
    candidates: Option<&Path>,
    progress: &Progress,
) -> Result<ExitCode> {
    let (data, _) = pipeline::load_input(input)?;
    let surface = match data {
        Input::Surface(mut s) => {
            let r = validate::surface(&mut s).map_err(|e| e.with_path(input))?;
            warn_all(&r.warnings);
            s
        }
        Input::Tets(mut m) => {
            let r = validate::tet_mesh(&mut m).map_err(|e| e.with_path(input))?;
            warn_all(&r.warnings);
            let adj = m.adjacency()?;
            m.boundary(&adj).surface
        }
    };
    let sk = skeleton::skeletonize(&surface, &skeleton::Options::default(), progress)?;
    io::polyline::write_skeleton(output, &sk)?;
    eprintln!(
        "{}: {} nodes, {} edges, {} cycles",
        output.display(),
        sk.nodes.len(),
        sk.edges.len(),
        sk.cycle_count()
    );
    if let Some(cpath) = candidates {
        let c = skeleton::candidates(
            &surface,
            Some(&sk),
            None,
            &skeleton::CandidateOptions::default(),
            progress,
        )?;
        io::polyline::write(cpath, &c.points, &c.edges())?;
        eprintln!("{}: {} candidates", cpath.display(), c.points.len());
    }
    Ok(ExitCode::SUCCESS)
}

fn batch_cmd(
    source: &Path,
    output: &Path,
    jobs: usize,
    shard: &str,
    pipe: &PipelineArgs,
) -> Result<ExitCode> {
    let (run, out) = run_options(pipe, None)?;
    let opts = stardec::batch::BatchOptions {
        run,
        output: out,
        shard: shard.parse()?,
        jobs: jobs.max(1),
    };
    let models = stardec::batch::list_models(source)?;
    if models.is_empty() {
        return Err(Error::Option(format!(
            "{}: no mesh files to process",
            source.display()
        )));
    }
    let records = stardec::batch::run_batch(&models, output, &opts, |r| {
        if let Ok(line) = serde_json::to_string(r) {
            println!("{line}");
        }
    })?;
    let ok = records.iter().filter(|r| r.status == "ok").count();
    eprintln!(
        "batch: {} models in this shard: {ok} ok, {} failed; records in {}",
        records.len(),
        records.len() - ok,
        output.display()
    );
    // 0: every model ok; 2: the batch ran but some models failed (see their records).
    Ok(if ok == records.len() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(2)
    })
}
