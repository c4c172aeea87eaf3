//! The templates of the reports and of the command line's text output (minijinja), compiled into the binary: HTML
//! pages (escaped) and text tables, with filters that write numbers as Rust does (`fixed`, `num`, `rfixed`, …).

use minijinja::Environment;
use serde::Serialize;

use crate::error::Result;

/// The shared style sheet, inlined into each report so that a report folder stands alone.
pub const STYLE: &str = include_str!("../templates/style.css");

fn environment() -> Result<Environment<'static>> {
    let mut env = Environment::new();
    env.set_keep_trailing_newline(true);
    // `x|fixed(n)`: a number with n decimals, as Rust's {:.n} writes it.
    env.add_filter("fixed", |v: f64, digits: usize| format!("{v:.digits$}"));
    // `x|num`: a number as Rust's {} writes it (18, 21.5).
    env.add_filter("num", |v: f64| format!("{v}"));
    // `x|signed(n)`: with its sign, n decimals.
    env.add_filter("signed", |v: f64, digits: usize| format!("{v:+.digits$}"));
    // `x|rfixed(w, n)`: n decimals, right-aligned in w columns.
    env.add_filter("rfixed", |v: f64, width: usize, digits: usize| {
        format!("{v:>width$.digits$}")
    });
    // `x|rpad(w)`: right-aligned in w columns.
    env.add_filter("rpad", |v: minijinja::Value, width: usize| {
        format!("{:>width$}", v.to_string())
    });
    // `s|csv`: a CSV field (RFC 4180): quoted, quotes doubled, when it holds a comma, a quote or a line break.
    env.add_filter("csv", |s: String| {
        if s.contains([',', '"', '\n', '\r']) {
            format!("\"{}\"", s.replace('"', "\"\""))
        } else {
            s
        }
    });
    // `s|pad(n)`: left-aligned in n columns.
    env.add_filter("pad", |s: String, width: usize| format!("{s:<width$}"));
    // `[a, b]|range_in`: "a–b in", or "—" for none.
    env.add_filter("range_in", |r: Option<Vec<f64>>| match r.as_deref() {
        Some([a, b]) => format!("{a}–{b} in"),
        _ => "—".to_string(),
    });
    env.add_template("demo.html", include_str!("../templates/demo.html"))?;
    env.add_template("design.html", include_str!("../templates/design.html"))?;
    env.add_template("volume.html", include_str!("../templates/volume.html"))?;
    env.add_template("design.txt", include_str!("../templates/design.txt"))?;
    env.add_template("evaluate.txt", include_str!("../templates/evaluate.txt"))?;
    env.add_template("crossval.txt", include_str!("../templates/crossval.txt"))?;
    env.add_template("simulate.txt", include_str!("../templates/simulate.txt"))?;
    env.add_template(
        "population.txt",
        include_str!("../templates/population.txt"),
    )?;
    env.add_template("mtf.txt", include_str!("../templates/mtf.txt"))?;
    env.add_template("mtf.csv", include_str!("../templates/mtf.csv"))?;
    env.add_template("simulate.csv", include_str!("../templates/simulate.csv"))?;
    env.add_template("segment.txt", include_str!("../templates/segment.txt"))?;
    env.add_template("segment.csv", include_str!("../templates/segment.csv"))?;
    env.add_template(
        "population.csv",
        include_str!("../templates/population.csv"),
    )?;
    Ok(env)
}

/// Renders template `name` with `context`.
pub fn render(name: &str, context: impl Serialize) -> Result<String> {
    Ok(environment()?.get_template(name)?.render(context)?)
}
