//! `cargo xtask compare-rows`: two rows of a published summary.json compared at the seed
//! level, so a reader can recompute any verdict from the published files.

use std::path::PathBuf;

#[derive(clap::Args)]
pub struct CompareRowsArgs {
    /// A summary.json, e.g. docs/results/paper/ablation/summary.json.
    pub summary: PathBuf,
    /// JSON pointer to the first row, e.g. /results/e1c/rows/1.
    #[arg(long)]
    pub a: String,
    /// JSON pointer to the second row.
    #[arg(long)]
    pub b: String,
    /// Equivalence margin in points (e.g. 5): the rows are equivalent when the
    /// difference's seed-aware interval lies within ± this.
    #[arg(long)]
    pub margin: Option<f64>,
}

pub fn run(args: &CompareRowsArgs) -> anyhow::Result<()> {
    let bytes = std::fs::read(&args.summary)
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.summary.display()))?;
    let summary: serde_json::Value = serde_json::from_slice(&bytes)
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.summary.display()))?;
    print!(
        "{}",
        omninav_lab::stats::compare_published(
            &summary,
            &args.a,
            &args.b,
            args.margin.map(|m| m / 100.0)
        )?
    );
    Ok(())
}
