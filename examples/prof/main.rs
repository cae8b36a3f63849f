use vidda::mesh::sphere::icosphere;
fn main() {
    let level: u32 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let runs: usize = std::env::args()
        .nth(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(100000);
    let mut total = 0usize;
    let t = std::time::Instant::now();
    for _ in 0..runs {
        let m = icosphere(std::hint::black_box(level));
        total += m.indices.len();
    }
    println!(
        "level {level}: {total} {:.2} us/build",
        t.elapsed().as_secs_f64() * 1e6 / runs as f64
    );
}
