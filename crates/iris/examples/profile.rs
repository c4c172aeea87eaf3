fn main() {
    let args: Vec<String> = std::env::args().collect();
    let img = wfiris_iris::GreyImage::open(std::path::Path::new(&args[1]))
        .unwrap()
        .blurred(3.0);
    let (cx, cy): (f32, f32) = (args[2].parse().unwrap(), args[3].parse().unwrap());
    for r in (40..160).step_by(4) {
        let mut s = 0.0;
        let mut n = 0;
        for a in (-35..45).chain(135..215) {
            let t = (a as f32).to_radians();
            if let Some(v) = img.sample(cx + r as f32 * t.cos(), cy + r as f32 * t.sin()) {
                s += v;
                n += 1;
            }
        }
        println!("{r} {:.3} {n}", s / n.max(1) as f32);
    }
}
