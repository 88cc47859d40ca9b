//! The markdown the reports are written in: tables and figure lines.

/// A markdown table.
pub fn md_table(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = format!(
        "| {} |\n|{}\n",
        header.join(" | "),
        "---|".repeat(header.len())
    );
    for r in rows {
        s.push_str(&format!("| {} |\n", r.join(" | ")));
    }
    s.push('\n');
    s
}

/// A markdown image line for a figure written by `Outputs::figure`.
pub fn md_figure(stem: &str, caption: &str) -> String {
    format!("![{caption}]({stem}.png)\n\n*{caption}* ([SVG]({stem}.svg))\n\n")
}
