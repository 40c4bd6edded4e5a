use tethermc::uq::problems::{problems, repeat};
use tethermc::uq::subset::Settings;
fn main() {
    let reps: usize = std::env::args().nth(1).map_or(20, |s| s.parse().unwrap());
    let s = Settings {
        p0: 0.1,
        per_level: 1000,
        max_levels: 10,
        seed: 0,
    };
    for p in problems() {
        let r = repeat(&p, &s, 1, reps);
        println!("{}: exact {:.4e} {:?}", p.name, p.exact, r);
    }
}
