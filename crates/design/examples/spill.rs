//! The corneal reflection's clipped area (mm² at the eye) and its part outside a pupil, for cameras through a range:
//! `cargo run --release -p wfiris-design --example spill -- [PUPIL_RADIUS_MM] [SENSOR] CAMERA...`.

use wfiris_capture::Detector;
use wfiris_optics::spec::{CameraSpec, SensorSpec};
use wfiris_optics::Camera;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let pupil_mm: f64 = if args.is_empty() {
        1.75
    } else {
        args.remove(0).parse()?
    };
    let sensor = if !args.is_empty() && SensorSpec::preset(&args[0]).is_ok() {
        Some(SensorSpec::preset(&args.remove(0))?)
    } else {
        None
    };
    if args.is_empty() {
        args = ["traditional", "wfc-cubic", "wfc-designed"]
            .map(String::from)
            .to_vec();
    }
    let detector = Detector::default();
    println!("camera\tdistance_in\tclipped_mm2\toutside_mm2");
    for name in &args {
        let mut spec = CameraSpec::resolve(name)?;
        if let Some(s) = &sensor {
            spec = spec.with_sensor(s);
        }
        let camera = Camera::from_spec(&spec)?;
        for i in 0..=13 {
            let d_in = 17.0 + i as f64;
            let s = wfiris_design::spill::spill(&camera, None, &detector, d_in * 25.4, pupil_mm)?;
            println!("{name}\t{d_in}\t{:.3}\t{:.3}", s.clipped_mm2, s.outside_mm2);
        }
    }
    Ok(())
}
