//! `seisig figures`: the paper's Figs 3-9 as PNG (or SVG) plus CSV.

use std::path::PathBuf;

use clap::Args;

use super::Outcome;
use crate::figures::paper_figures;
use crate::output::{atomic, plot};
use crate::{Error, Result};

/// Options of `seisig figures`.
#[derive(Debug, Args)]
#[command(after_help = "Example:\n  seisig figures --out docs/figures")]
pub struct FiguresArgs {
    /// Directory to write figN.png and figN.csv into (created if missing).
    #[arg(long, value_name = "DIR", default_value = "figures")]
    pub out: PathBuf,
    /// Write SVG instead of PNG.
    #[arg(long)]
    pub svg: bool,
}

/// Run `seisig figures`.
pub fn run(args: &FiguresArgs) -> Result<Outcome> {
    std::fs::create_dir_all(&args.out).map_err(|e| Error::Write {
        path: args.out.clone(),
        message: e.to_string(),
    })?;
    let figures = paper_figures()?;
    // Render all before writing any, so a failure leaves the old set whole.
    let ext = if args.svg { "svg" } else { "png" };
    let mut files = Vec::new();
    for f in &figures {
        let path = args.out.join(format!("fig{}.{ext}", f.number));
        let bytes = plot::render_for(&path, &f.figure)?;
        files.push((path, bytes));
        files.push((args.out.join(format!("fig{}.csv", f.number)), f.csv.clone()));
    }
    atomic::write_all(&files)?;
    for f in &figures {
        println!("fig{}.{ext}  fig{}.csv  {}", f.number, f.number, f.caption);
    }
    println!("wrote {} files to {}", files.len(), args.out.display());
    Ok(Outcome::Done)
}
