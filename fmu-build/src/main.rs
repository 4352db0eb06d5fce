//! `fmu-build`: the project's command. With no subcommand it builds and packages every FMU.

mod cargo_build;
mod fmu;
mod package;
mod timestamp;
mod units;

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser)]
#[command(version, about = "Build, package and run the robot-arm FMUs")]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Build every unit's cdylib and write target/fmu/<id>.fmu (the default).
    Build(BuildArgs),
}

#[derive(clap::Args, Default)]
struct BuildArgs {
    /// Where the .fmu files go [default: <target>/fmu].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Cargo profile for the units' binaries [default: this command's own profile].
    #[arg(long)]
    profile: Option<String>,
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command.unwrap_or(Command::Build(BuildArgs::default())) {
        Command::Build(args) => {
            let out = args.out.unwrap_or_else(|| cargo_build::target_dir().join("fmu"));
            let profile = args.profile.as_deref().unwrap_or(cargo_build::own_profile());
            for path in fmu::build_all(&out, profile)? {
                println!("wrote {}", path.display());
            }
        }
    }
    Ok(())
}
