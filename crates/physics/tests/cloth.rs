//! The dense cloth's laws: forces are the negative gradient of the energy,
//! jaw vertices follow the gripper exactly, a hanging sheet settles to
//! equilibrium, and a fold does not pass through itself.

use drape_geom::{Point3, Pose, Real, Vector3};
use drape_physics::ambient::Table;
use drape_physics::cloth::contact::{SelfContact, self_intersections};
use drape_physics::cloth::{
    Cloth, ClothMaterial, ClothSim, RelaxParams, Rest, Stillness, Surroundings, grid_mesh,
};

fn cotton() -> ClothMaterial {
    ClothMaterial {
        areal_density_kg_m2: 0.25,
        stretch_n_m: 500.0,
        poisson: 0.3,
        shear_n_m: 60.0,
        bending_n_m: 5e-5,
    }
}

fn sheet(nx: usize, ny: usize, w: Real, h: Real) -> Cloth {
    let (uv, tri) = grid_mesh(nx, ny, w, h).unwrap();
    Cloth::new(uv, tri, cotton()).unwrap()
}

#[test]
fn forces_are_the_negative_gradient_of_the_energy() {
    let cloth = sheet(6, 5, 0.1, 0.08);
    // A crumpled state touching the table and itself.
    let x: Vec<Point3> = cloth
        .rest_uv
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let s = i as Real;
            Point3::new(
                p.x * 0.9 + 0.002 * s.sin(),
                p.y * 1.05,
                0.003 * (3.0 * s).cos() - 0.001,
            )
        })
        .collect();
    let surroundings = Surroundings {
        table: Some(Table {
            z_m: 0.0,
            stiffness_n_m: 200.0,
        }),
        self_contact: Some(SelfContact {
            thickness_m: 0.03,
            exclusion_m: 0.0,
            ..SelfContact::default()
        }),
        ..Surroundings::default()
    };
    let mut sim = ClothSim::new(cloth, x.clone(), surroundings).unwrap();
    let mut gradient = vec![Vector3::zeros(); x.len()];
    sim.potential_gradient(&x, &mut gradient);
    let h = 1e-7;
    let mut worst: Real = 0.0;
    for v in 0..x.len() {
        for k in 0..3 {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[v][k] += h;
            xm[v][k] -= h;
            let fd = (sim.potential_energy(&xp) - sim.potential_energy(&xm)) / (2.0 * h);
            worst = worst.max((fd - gradient[v][k]).abs() / (1e-3 + gradient[v][k].abs()));
        }
    }
    assert!(worst < 1e-4, "worst relative gradient error {worst}");
}

#[test]
fn jaw_vertices_follow_the_gripper_exactly() {
    let cloth = sheet(9, 9, 0.2, 0.2);
    let x0 = cloth.flat_positions(&Pose::translation(0.0, 0.0, 1.0));
    let mut sim = ClothSim::new(cloth, x0, Surroundings::default()).unwrap();
    let jaw: Vec<usize> = vec![0, 1, 9, 10];
    let mut world_from_grip = Pose::translation(0.0, 0.0, 1.0);
    let attachment = sim.attach(&jaw, &world_from_grip);
    let params = RelaxParams::default();
    for k in 1..=5 {
        world_from_grip = Pose::new(
            Vector3::new(0.01 * k as Real, 0.0, 1.0 + 0.02 * k as Real),
            Vector3::new(0.0, 0.1 * k as Real, 0.05),
        );
        sim.move_attachment(&attachment, &world_from_grip);
        sim.step(0.05, &params).unwrap();
        for &(v, p_in_grip) in &attachment.vertices {
            assert_eq!(
                sim.x[v],
                world_from_grip * p_in_grip,
                "vertex {v} left the jaws"
            );
        }
    }
    sim.detach(&attachment);
    assert!(sim.pin_target(0).is_none());
}

#[test]
fn sheet_hanging_from_a_corner_settles_to_equilibrium() {
    let cloth = sheet(11, 15, 0.5, 0.7);
    let x0 = cloth.flat_positions(&Pose::translation(0.0, 0.0, 1.5));
    let mut sim = ClothSim::new(cloth, x0.clone(), Surroundings::default()).unwrap();
    sim.pin(0, x0[0]);
    let params = RelaxParams::default();
    let report = sim.settle(&params).unwrap();
    assert!(report.settled, "{report:?}");
    assert!(
        report.max_speed_m_s < params.speed_tol_m_s && report.max_residual < params.residual_tol
    );
    // Without contact the pattern never changes: every factorisation
    // reuses the analysis made when the cloth was built.
    assert_eq!(sim.solver_counts(), (report.factorizations, 0));
    // Equilibrium: another settle from here barely moves anything.
    let before = sim.x.clone();
    let again = sim.settle(&params).unwrap();
    assert!(again.steps <= 2, "{again:?}");
    let moved = sim
        .x
        .iter()
        .zip(&before)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, Real::max);
    assert!(moved < 2e-3, "moved {moved} m");
    // The pinned corner is the highest point and the sheet hangs about its
    // diagonal's length below it (it is 0.86 m).
    let top = sim.x.iter().map(|p| p.z).fold(Real::MIN, Real::max);
    let bottom = sim.x.iter().map(|p| p.z).fold(Real::MAX, Real::min);
    assert!((top - x0[0].z).abs() < 1e-12);
    assert!(
        (0.8..0.9).contains(&(top - bottom)),
        "extent {}",
        top - bottom
    );
}

#[test]
fn a_fold_laid_on_the_table_does_not_pass_through_itself() {
    // Lay a sheet flat, pick up one edge and fold the far 40 % of the sheet
    // over onto the rest, lower it, let go and settle: the fold must not
    // cross itself. (Folded in half, the edge lands exactly on the sheet's
    // other edge, and whether it stays on top is a knife-edge.)
    let (nx, ny, w) = (13, 7, 0.24);
    let cloth = sheet(nx, ny, w, 0.12);
    let x0 = cloth.flat_positions(&Pose::translation(0.0, 0.0, 0.0005));
    let surroundings = Surroundings {
        table: Some(Table {
            z_m: 0.0,
            stiffness_n_m: 200.0,
        }),
        self_contact: Some(SelfContact::default()),
        ..Surroundings::default()
    };
    let mut sim = ClothSim::new(cloth, x0, surroundings).unwrap();
    let edge: Vec<usize> = (0..ny).map(|j| j * nx + nx - 1).collect();
    let mut world_from_grip = Pose::identity();
    let attachment = sim.attach(&edge, &world_from_grip);
    let params = RelaxParams {
        max_steps: 60,
        ..RelaxParams::default()
    };
    // Swing the edge over in a half circle about the middle line.
    let steps = 24;
    for k in 1..=steps {
        let angle = std::f64::consts::PI * k as Real / steps as Real;
        let lift = 0.01 * (1.0 - k as Real / steps as Real);
        let hinge = Vector3::new(0.6 * w, 0.0, 0.0);
        let rotation = nalgebra::UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -angle);
        let centre = Vector3::new(0.6 * w, 0.0, 0.006 + lift);
        world_from_grip = Pose::from_parts(
            nalgebra::Translation3::from(centre - rotation * hinge),
            rotation,
        );
        sim.move_attachment(&attachment, &world_from_grip);
        for _ in 0..3 {
            sim.step(0.03, &params).unwrap();
        }
    }
    sim.detach(&attachment);
    sim.settle(&params).unwrap();
    // Contact pairs come and go, but the pattern is analysed anew only when
    // they outgrow it: 8 analyses for 240 factorisations here.
    let (factorizations, analyses) = sim.solver_counts();
    assert!(
        analyses >= 1 && 20 * analyses <= factorizations,
        "{analyses} analyses for {factorizations} factorisations"
    );
    assert_eq!(self_intersections(&sim.x, &sim.cloth.triangles), 0);
    // The folded edge lies on top of the far edge, at least a thickness up.
    let top = (0..ny)
        .map(|j| sim.x[j * nx + nx - 1].z)
        .fold(Real::MAX, Real::min);
    assert!(top > 0.002, "folded edge at z = {top}");
    let folded_x = (0..ny).map(|j| sim.x[j * nx + nx - 1].x).sum::<Real>() / ny as Real;
    assert!(folded_x < 0.5 * w, "the edge came back: x = {folded_x}");
}

/// A 10 cm square sheet in a vertical plane, pinned at one corner, started
/// with an edge hanging from it, 45° from its rest (the diagonal hanging
/// down): stiff in its plane, it swings there as a rigid pendulum.
fn pendulum() -> ClothSim {
    let cloth = sheet(5, 5, 0.1, 0.1);
    let x0: Vec<Point3> = cloth
        .rest_uv
        .iter()
        .map(|p| Point3::new(p.x, 0.0, 1.0 - p.y))
        .collect();
    let mut sim = ClothSim::new(cloth, x0.clone(), Surroundings::default()).unwrap();
    sim.pin(0, x0[0]);
    sim
}

/// The [`pendulum`]'s rest: settled to tolerances far tighter than the
/// defaults, the reference a swing is measured from.
fn pendulum_rest() -> Vec<Point3> {
    let tight = RelaxParams {
        speed_tol_m_s: 1e-7,
        residual_tol: 1e-7,
        newton_tol: 0.0,
        max_steps: 4000,
        ..RelaxParams::default()
    };
    let mut reference = pendulum();
    assert!(reference.settle(&tight).unwrap().settled);
    reference.x
}

fn farthest_from(x: &[Point3], rest: &[Point3]) -> Real {
    x.iter()
        .zip(rest)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, Real::max)
}

#[test]
fn the_settle_criterion_stops_a_swinging_hang_at_rest_and_not_at_a_turning_point() {
    let params = RelaxParams::default();
    let rest = pendulum_rest();
    // Its rest: the diagonal from the pinned corner hangs straight down.
    let far = rest[24] - rest[0];
    assert!(far.x.abs() < 1e-4 && far.z < -0.14, "{far:?}");

    // Short steps follow the swing. At its first turning point the sheet
    // stands still for an instant, far from rest: a criterion of speed
    // alone stops there, the settle criterion does not.
    let mut swinging = pendulum();
    let mut turning_point = None;
    let mut stopped = None;
    for k in 0..8000 {
        let step = swinging.step(1e-3, &params).unwrap();
        let off = farthest_from(&swinging.x, &rest);
        if turning_point.is_none() && step.max_speed_m_s < params.speed_tol_m_s {
            turning_point = Some((k, off, params.at_rest(&step)));
        }
        if params.at_rest(&step) {
            stopped = Some((k, off));
            break;
        }
    }
    let (k_turn, off_turn, at_rest_there) = turning_point.expect("the swing turns");
    assert!(off_turn > 0.05, "turned {off_turn} m from rest");
    assert!(
        !at_rest_there,
        "stopped at the turning point, step {k_turn}"
    );
    let (k_stop, off_stop) = stopped.expect("the swing comes to rest");
    assert!(k_stop > k_turn);
    assert!(off_stop < 5e-3, "stopped {off_stop} m from rest");

    // The settle's own steps stop within the same tolerance.
    let mut settling = pendulum();
    let report = settling.settle(&params).unwrap();
    assert!(report.settled, "{report:?}");
    assert!(
        report.max_speed_m_s < params.speed_tol_m_s && report.max_residual < params.residual_tol
    );
    assert!(farthest_from(&settling.x, &rest) < 5e-3);
}

/// A clone of a cloth in motion (its velocities, pins and factorised
/// system with it) goes on exactly as the original does: a test rig may
/// branch several actions off one hold.
#[test]
fn a_clone_of_a_swinging_cloth_goes_on_exactly_as_the_original() {
    let params = RelaxParams::default();
    let mut original = pendulum();
    for _ in 0..20 {
        original.step(5e-3, &params).unwrap();
    }
    let mut branch = original.clone();
    for _ in 0..20 {
        original.step(5e-3, &params).unwrap();
        branch.step(5e-3, &params).unwrap();
    }
    assert_eq!(original.x, branch.x);
    assert_eq!(original.v, branch.v);
    // And it is a branch: moving its pin leaves the original where it was.
    let before = original.x.clone();
    branch.pin(0, branch.x[0] + Vector3::new(0.05, 0.0, 0.0));
    branch.step(5e-3, &params).unwrap();
    assert_eq!(original.x, before);
    assert_ne!(branch.x, before);
}

/// The stillness test of a robot's wait on scripted motions: a vertex
/// creeping at 0.4 mm/s is still once the window has passed, not before; one
/// moving at 2 cm/s never is; pinned vertices do not count.
#[test]
fn stillness_is_staying_within_the_tolerance_for_the_window() {
    let (tol, window, dt) = (0.01, 0.5, 0.1);
    let at = |speed: Real, t: Real| {
        vec![
            Point3::new(speed * t, 0.0, 0.0),
            Point3::new(0.0, 0.0, 9.0 * t),
        ]
    };
    let free = |i: usize| i == 0;
    // Creeping: still from the step that completes the window.
    let mut creep = Stillness::new(&at(4e-4, 0.0));
    let still: Vec<bool> = (1..=8)
        .map(|k| {
            let t = k as Real * dt;
            creep.still(&at(4e-4, t), free, t, 4e-4, tol, window)
        })
        .collect();
    assert_eq!(still, [false, false, false, false, true, true, true, true]);
    // Moving at 2 cm/s (below nothing): the 5 mm reach is left every
    // quarter second, restarting the window.
    let mut moving = Stillness::new(&at(0.02, 0.0));
    assert!((1..=50).all(|k| {
        let t = k as Real * dt;
        !moving.still(&at(0.02, t), free, t, 0.02, tol, window)
    }));
    // Slow on average but too fast at the last step: not still.
    let mut jerk = Stillness::new(&at(0.0, 0.0));
    assert!(!jerk.still(&at(0.0, 1.0), free, 1.0, 0.02, tol, window));
    // A reach of exactly 5 mm over the window keeps it; 5.1 mm restarts it.
    let mut edge = Stillness::new(&at(0.0, 0.0));
    assert!(edge.still(&at(0.005, 1.0), free, 0.5, 0.0, tol, window));
    let mut past = Stillness::new(&at(0.0, 0.0));
    assert!(!past.still(&at(0.0051, 1.0), free, 0.5, 0.0, tol, window));
    assert!(!past.still(&at(0.0051, 1.0), free, 0.9, 0.0, tol, window));
    assert!(past.still(&at(0.0051, 1.0), free, 1.0, 0.0, tol, window));
}

#[test]
fn a_wait_for_stillness_stops_a_swing_near_rest_and_not_at_a_turning_point() {
    let params = RelaxParams::default();
    let (window, tol) = (0.5, params.speed_tol_m_s);
    let rest = pendulum_rest();
    // Short steps follow the swing; the stillness test sees each.
    let mut swinging = pendulum();
    let mut stillness = Stillness::new(&swinging.x);
    let mut turning_point = None;
    let mut stopped = None;
    let h = 1e-3;
    for k in 1..=8000 {
        let step = swinging.step(h, &params).unwrap();
        let off = farthest_from(&swinging.x, &rest);
        let still = stillness.still(
            &swinging.x,
            |i| i != 0,
            k as Real * h,
            step.max_speed_m_s,
            tol,
            window,
        );
        if turning_point.is_none() && step.max_speed_m_s < tol {
            turning_point = Some((k, off, still));
        }
        if still {
            stopped = Some((k, off));
            break;
        }
    }
    let (k_turn, off_turn, still_there) = turning_point.expect("the swing turns");
    assert!(off_turn > 0.05, "turned {off_turn} m from rest");
    assert!(!still_there, "still at the turning point, step {k_turn}");
    let (k_stop, off_stop) = stopped.expect("the swing comes to rest");
    assert!(k_stop > k_turn);
    // Within the window's reach of rest (5 mm), and short of equilibrium's
    // wait: the criterion of a robot that sees the cloth hang still.
    assert!(off_stop < tol * window, "stopped {off_stop} m from rest");
}

#[test]
fn a_wait_ends_at_its_cap_or_once_still() {
    let params = RelaxParams::default();
    let still = |cap_s: Real| RelaxParams {
        rest: Rest::Still {
            window_s: 0.5,
            cap_s,
        },
        ..params
    };
    // Capped at 0.3 s: the swing is not still by then; the last step ends
    // at the cap exactly.
    let mut capped = pendulum();
    let report = capped.settle(&still(0.3)).unwrap();
    assert!(!report.settled, "{report:?}");
    assert!((report.simulated_s - 0.3).abs() < 1e-12, "{report:?}");
    // Uncapped: still within 5 mm of rest, sooner than at equilibrium.
    let mut waiting = pendulum();
    let wait = waiting.settle(&still(Real::INFINITY)).unwrap();
    assert!(wait.settled, "{wait:?}");
    let mut settling = pendulum();
    let settle = settling.settle(&params).unwrap();
    assert!(settle.settled);
    assert!(
        wait.simulated_s <= settle.simulated_s,
        "{wait:?} {settle:?}"
    );
    assert!(farthest_from(&waiting.x, &settling.x) < 5e-3);
}
