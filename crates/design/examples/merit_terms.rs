//! The merit and its terms for masks of the default design problem:
//! `cargo run --release -p wfiris-design --example merit_terms -- [CONFIG.toml|-] C2,C3,C4,C5,C7 ...` (waves at the
//! lens wavelength, one value per free term; default: the start and the shipped `wfc-designed`).

use wfiris_design::{DesignConfig, Problem};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let first = args.first().cloned().unwrap_or_default();
    let cfg = if first.ends_with(".toml") {
        args.remove(0);
        DesignConfig::from_toml(&std::fs::read_to_string(&first)?, &first)?
    } else {
        if first == "-" {
            args.remove(0);
        }
        DesignConfig::default()
    };
    if args.is_empty() {
        args = vec![
            "0,10,0,0,0".into(),
            "2.529218,10.863263,-0.461207,-1.595942,0.187036".into(),
        ];
    }
    let problem = Problem::new(&cfg)?;
    for a in &args {
        let p: Vec<f64> = a.split(',').map(|v| v.parse()).collect::<Result<_, _>>()?;
        let t = std::time::Instant::now();
        let e = problem.evaluate(&p);
        println!(
            "{a}: merit {:.4} ({:.0} ms)\n  {:?}",
            e.merit,
            t.elapsed().as_secs_f64() * 1e3,
            e.terms
        );
    }
    Ok(())
}
