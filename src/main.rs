//! The `stardec` command line: a thin shell over the library (parse, call, write).

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "stardec",
    version,
    about = "Exact guarding, certified star decomposition and bijective ball maps of 3D solids"
)]
struct Cli {
    /// Do not draw progress bars.
    #[arg(long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print counts, genus, volume, bounding box and the validation verdict of a mesh file.
    Info { file: std::path::PathBuf },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result: stardec::Result<()> = match cli.command {
        Command::Info { file } => {
            eprintln!("info: not yet available for {}", file.display());
            Err(stardec::Error::Option("info is not built yet".into()))
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
