//! The page: markup for what does not move (the map, the legend, the controls), the
//! embedded document, and the player script and style, all inline.
//!
//! The markup is polyglot: it parses as HTML and as XML (every element closed, every
//! attribute quoted, the script inside a commented CDATA section, the JSON free of `<`
//! and `&`), so a test can check it with an XML parser.

use crate::Scene;
use crate::data::{View, fixed};
use serde_json::Value;
use std::fmt::Write as _;

pub const DATA_OPEN: &str = "<script type=\"application/json\" id=\"replay-data\">";

const SCRIPT: &str = include_str!("../assets/player.js");
const STYLE: &str = include_str!("../assets/player.css");

/// Text for markup: the five characters XML reserves, escaped.
fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// The document as JSON that can sit in a script element of an XML parse: `<`, `>` and
/// `&` occur in JSON only inside strings, where `\u` escapes mean the same.
fn embedded_json(data: &Value) -> String {
    serde_json::to_string(data)
        .expect("a JSON value serialises")
        .replace('<', "\\u003c")
        .replace('>', "\\u003e")
        .replace('&', "\\u0026")
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or(0.0)
}

fn pt(v: &Value) -> (f64, f64) {
    (num(&v[0]), num(&v[1]))
}

/// The map in world coordinates (the group's transform flips y): bounds, static
/// obstacles, mover lanes, targets and the start; then the movers and each track's robot
/// at step 0, which the script moves.
fn map_svg(data: &Value, view: &View) -> String {
    let mut s = String::new();
    let f = |v: f64| fixed(v, 3);
    writeln!(
        s,
        r#"<svg id="map" xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" role="img" aria-label="map">"#,
        w = fixed(view.width, 0),
        h = fixed(view.height, 0),
    )
    .unwrap();
    writeln!(
        s,
        r#"<g id="world" transform="{}">"#,
        view.world_transform()
    )
    .unwrap();
    let b = &data["bounds"];
    let (x0, y0, x1, y1) = (num(&b[0]), num(&b[1]), num(&b[2]), num(&b[3]));
    writeln!(
        s,
        r#"<rect id="bounds" class="bounds" x="{}" y="{}" width="{}" height="{}"/>"#,
        f(x0),
        f(y0),
        f(x1 - x0),
        f(y1 - y0)
    )
    .unwrap();
    for o in data["statics"].as_array().into_iter().flatten() {
        if let Some(d) = o.get("disc") {
            writeln!(
                s,
                r#"<circle class="static" cx="{}" cy="{}" r="{}"/>"#,
                f(num(&d[0])),
                f(num(&d[1])),
                f(num(&d[2]))
            )
            .unwrap();
        } else if let Some(ps) = o["polygon"].as_array() {
            let points: Vec<String> = ps
                .iter()
                .map(|p| {
                    let (x, y) = pt(p);
                    format!("{},{}", f(x), f(y))
                })
                .collect();
            writeln!(
                s,
                r#"<polygon class="static" points="{}"/>"#,
                points.join(" ")
            )
            .unwrap();
        }
    }
    for l in data["mover_lanes"].as_array().into_iter().flatten() {
        writeln!(
            s,
            r#"<line class="lane" x1="{}" y1="{}" x2="{}" y2="{}"/>"#,
            f(num(&l[0])),
            f(num(&l[1])),
            f(num(&l[2])),
            f(num(&l[3]))
        )
        .unwrap();
    }
    let tr = num(&data["target_radius"]);
    for (i, t) in data["targets"].as_array().into_iter().flatten().enumerate() {
        let (x, y) = pt(t);
        writeln!(
            s,
            r#"<circle id="target-{i}" class="target" cx="{}" cy="{}" r="{}"/>"#,
            f(x),
            f(y),
            f(tr)
        )
        .unwrap();
    }
    let st = &data["start"];
    writeln!(
        s,
        r#"<circle class="start" cx="{}" cy="{}" r="{}"/>"#,
        f(num(&st[0])),
        f(num(&st[1])),
        f(0.15)
    )
    .unwrap();
    let movers0 = data["movers"][0].as_array().cloned().unwrap_or_default();
    for (i, rad) in data["mover_radii"]
        .as_array()
        .into_iter()
        .flatten()
        .enumerate()
    {
        writeln!(
            s,
            r#"<circle id="mover-{i}" class="mover" cx="{}" cy="{}" r="{}"/>"#,
            f(num(&movers0[2 * i])),
            f(num(&movers0[2 * i + 1])),
            f(num(rad))
        )
        .unwrap();
    }
    let fp = &data["footprint"];
    let (len, wid) = (num(&fp[0]), num(&fp[1]));
    let start = format!(
        "translate({} {}) rotate({})",
        f(num(&st[0])),
        f(num(&st[1])),
        fixed(num(&st[2]).to_degrees(), 2)
    );
    for (k, t) in data["tracks"].as_array().into_iter().flatten().enumerate() {
        let colour = t["colour"].as_str().unwrap_or("#000");
        writeln!(
            s,
            r#"<g id="track-{k}" class="track" style="--c: {colour}">
<polyline id="trail-{k}" class="trail" points=""/>
<g id="fan-{k}" class="fan" transform="{start}"><path class="fan-area" d=""/><path class="fan-rays" d=""/></g>
<g id="robot-{k}" class="robot" transform="{start}">
<rect class="body" x="{}" y="{}" width="{}" height="{}"/>
<path class="heading" d="M 0 0 L {} 0"/>
<line class="cmd" x1="0" y1="0" x2="0" y2="0"/>
<line class="vel" x1="0" y1="0" x2="0" y2="0"/>
</g>
</g>"#,
            f(-len / 2.0),
            f(-wid / 2.0),
            f(len),
            f(wid),
            f(len / 2.0),
        )
        .unwrap();
    }
    s.push_str("</g>\n");
    // Target numbers, outside the flipped group so that the text reads upright.
    for (i, t) in data["targets"].as_array().into_iter().flatten().enumerate() {
        let (x, y) = pt(t);
        let (px, py) = view.pixel(x, y);
        writeln!(
            s,
            r#"<text class="target-label" x="{}" y="{}">{}</text>"#,
            fixed(px, 1),
            fixed(py + 4.0, 1),
            i + 1
        )
        .unwrap();
    }
    s.push_str("</svg>\n");
    s
}

fn legend(data: &Value) -> String {
    let mut s = String::from("<ul id=\"legend\">\n");
    for (k, t) in data["tracks"].as_array().into_iter().flatten().enumerate() {
        let rec = &t["record"];
        writeln!(
            s,
            r#"<li id="legend-{k}" data-track="{k}" style="--c: {c}" title="click or press {n}: the fan, plots and follow show this track"><span class="swatch"></span><b>{name}</b> <span class="outcome">{outcome}</span> <span class="facts">{steps} steps, {reached}/{targets} targets, {coll} collisions, return {ret}</span></li>"#,
            c = t["colour"].as_str().unwrap_or("#000"),
            n = k + 1,
            name = esc(t["name"].as_str().unwrap_or("")),
            outcome = esc(rec["outcome"].as_str().unwrap_or("")),
            steps = rec["steps"],
            reached = rec["targets_reached"],
            targets = rec["targets"],
            coll = rec["collisions"],
            ret = fixed(num(&rec["reward"]), 1),
        )
        .unwrap();
    }
    s.push_str("</ul>\n");
    s
}

const CONTROLS: &str = r#"<div id="controls">
<button id="play" type="button" title="play or pause (space)">play</button>
<button id="back" type="button" title="one step back (left arrow; shift: 10)">&#9664;</button>
<button id="forward" type="button" title="one step on (right arrow; shift: 10)">&#9654;</button>
<input id="scrub" type="range" min="0" max="0" value="0" step="1" aria-label="step"/>
<label>speed <select id="speed" title="playback speed (- and +)">
<option value="0.25">0.25x</option><option value="0.5">0.5x</option><option value="1" selected="selected">1x</option><option value="2">2x</option><option value="4">4x</option><option value="8">8x</option><option value="16">16x</option>
</select></label>
<span id="clock">step 0</span>
<label><input id="show-lidar" type="checkbox" checked="checked"/> LiDAR (l)</label>
<label><input id="show-trails" type="checkbox" checked="checked"/> trails (t)</label>
<label><input id="follow" type="checkbox"/> follow, zoomed (f)</label>
</div>
<svg id="strip" xmlns="http://www.w3.org/2000/svg" width="760" height="10"></svg>
"#;

const HELP: &str = "<p class=\"help\">Keys: space play/pause · ←/→ one step (shift: 10) · Home/End · −/+ speed · 1–9 choose the track the fan, plots and follow show · l LiDAR · t trails · f follow the track zoomed in · 0 whole map. \
Map: wheel to zoom, drag to pan, double-click for the whole map. \
The URL's <code>#step=N</code> opens the page at step N. Solid arrow: actual velocity; dashed: commanded (1 s of travel). \
Red footprint: in contact (orange: with a mover). Fan: the LiDAR's per-sector minima of the followed track.</p>\n";

/// The whole page.
pub fn render(scene: &Scene, data: &Value) -> String {
    let view = View::of(scene);
    let mut s = String::new();
    s.push_str("<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n");
    s.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"/>\n");
    writeln!(s, "<title>{}</title>", esc(&scene.title)).unwrap();
    writeln!(s, "<style>\n{STYLE}</style>\n</head>\n<body>").unwrap();
    writeln!(s, "<h1>{}</h1>", esc(&scene.title)).unwrap();
    writeln!(s, "<p class=\"subtitle\">{}</p>", esc(&scene.subtitle)).unwrap();
    s.push_str(&legend(data));
    s.push_str("<div id=\"stage\">\n");
    s.push_str(&map_svg(data, &view));
    s.push_str("<table id=\"readout\"></table>\n</div>\n");
    s.push_str(CONTROLS);
    s.push_str("<div id=\"plots\"></div>\n");
    s.push_str(HELP);
    writeln!(s, "{DATA_OPEN}{}</script>", embedded_json(data)).unwrap();
    writeln!(s, "<script>//<![CDATA[\n{SCRIPT}//]]></script>").unwrap();
    s.push_str("</body>\n</html>\n");
    s
}
