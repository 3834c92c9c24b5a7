#[path = "../tests/common/mod.rs"]
mod common;
use grasp_opt::quality::fast::boundary_distance;
fn main() {
    let args: Vec<u64> = std::env::args().skip(1).map(|a| a.parse().unwrap()).collect();
    let (kind, w) = common::wrench_sets::random_kind_set(args[0], 3, 60);
    let r = boundary_distance(&w);
    println!("{kind:?} n={} {r:?}", w.len());
    let h = w.iter().map(|x| r.worst_wrench.dot(x)).fold(f64::NEG_INFINITY, f64::max);
    println!("h(worst)={h:e}");
}
#[allow(dead_code)]
fn unused() {}
