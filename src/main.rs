//! The `stardec` command line: a thin shell over the library (parse arguments, call the
//! library, write files, print). Errors go to standard error with a non-zero exit status.

use clap::{Args, Parser, Subcommand};
use stardec::io::{self, Input};
use stardec::mesh::validate;
use stardec::{pipeline, tetrahedralize, Error, Result};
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
}

/// Tetrahedralization options shared by the commands that mesh surfaces.
#[derive(Args, Clone, Debug)]
struct TetArgs {
    /// Maximal radius-edge ratio of a tet (TetGen -q); 0 disables quality refinement.
    #[arg(long, default_value_t = 1.414)]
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
    let result = match cli.command {
        Command::Info { file, json } => info(&file, json),
        Command::Convert { input, output } => convert(&input, &output),
        Command::Tetrahedralize { input, output, tet } => tetrahedralize_cmd(&input, &output, &tet),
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

fn fmt_bbox(b: &stardec::mesh::Aabb) -> String {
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

fn tetrahedralize_cmd(input: &Path, output: &Path, tet: &TetArgs) -> Result<ExitCode> {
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
    let p = pipeline::prepare(input_data, &tet.options()).map_err(|e| e.with_path(input))?;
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
