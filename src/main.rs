fn main() {
    let spec = robofish::sim::RunSpec::new(robofish::model::Fish::prototype());
    let t = std::time::Instant::now();
    let r = robofish::sim::simulate(&spec, &mut |_| {}).unwrap();
    println!("{}", serde_json::to_string_pretty(&r).unwrap());
    eprintln!("{:?}", t.elapsed());
}
