//! The `spotdog` command line: parse, load, call the library, print.

use clap::Parser;

/// Train and evaluate a slope-adaptive trot gait for the Spot Dog quadruped.
#[derive(Debug, Parser)]
#[command(name = "spotdog", version, about, long_about = None)]
struct Cli {}

fn main() {
    let Cli {} = Cli::parse();
}
