//! Diagnostics: where equilibria lie and what they look like.
use cablespace_equilibrium::scan::fibonacci_sphere;
use cablespace_equilibrium::*;
use cablespace_model::Robot;

fn main() {
    let robot = Robot::preset("ls2n-psw").unwrap();
    let args: Vec<String> = std::env::args().collect();
    let id: u64 = args[1].parse().unwrap();
    let arr = robot.arrangement(id).unwrap();
    let s = Setup::new(&robot, &arr).unwrap();
    let grid = &robot.workspace.grid;
    let step: usize = args[2].parse().unwrap();
    let dirs = fibonacci_sphere(300);
    let (mut none, mut slack, mut unstable, mut ok) = (0, 0, 0, 0);
    for i in (0..grid.len()).step_by(step) {
        let p = grid.point(i);
        // dense samples on rays: collect examine() at sign changes
        let (mut any, mut inb, mut stab) = (false, false, false);
        let mut curvs = vec![];
        for n in &dirs {
            let mut prev = f64::NAN;
            for k in 0..=30 {
                let phi = n * (s.tilt_max * k as f64 / 30.0);
                let g = Pose::new(&s, &p, &phi).map_or(f64::NAN, |x| x.g_normalised());
                if prev.is_finite() && g.is_finite() && (g > 0.0) != (prev > 0.0) {
                    // crude: examine at the sample (not the root) with a looser residual not available; use bisection-free midpoint
                    let mut a = s.tilt_max * (k - 1) as f64 / 30.0;
                    let mut b = s.tilt_max * k as f64 / 30.0;
                    let mut ga = prev;
                    for _ in 0..50 {
                        let m = 0.5 * (a + b);
                        let gm = Pose::new(&s, &p, &(n * m)).unwrap().g_normalised();
                        if (gm > 0.0) == (ga > 0.0) {
                            a = m;
                            ga = gm
                        } else {
                            b = m
                        }
                    }
                    if let Some(e) = examine(&s, &p, &(n * (0.5 * (a + b)))) {
                        any = true;
                        if e.margin >= -1e-5 {
                            inb = true;
                            curvs.push(e.curvature);
                            if e.curvature > 0.0 {
                                stab = true;
                            }
                        }
                    }
                }
                prev = g;
            }
        }
        match (any, inb, stab) {
            (false, _, _) => none += 1,
            (true, false, _) => slack += 1,
            (true, true, false) => unstable += 1,
            _ => ok += 1,
        }
        if i % (step * 20) == 0 && !curvs.is_empty() {
            curvs.sort_by(|a, b| a.total_cmp(b));
            println!(
                "point {i}: curvatures min {:.3e} med {:.3e} max {:.3e}",
                curvs[0],
                curvs[curvs.len() / 2],
                curvs[curvs.len() - 1]
            );
        }
    }
    println!(
        "no equilibrium in ball {none}, only slack/over {slack}, in bounds but unstable {unstable}, admissible {ok}"
    );
}
