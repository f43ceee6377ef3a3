use drape_garment::{GarmentModel, GarmentSpec, Style};
use drape_physics::spring_model::{HangParams, Hold, hang};
fn main() {
    let node: usize = std::env::args().nth(1).unwrap().parse().unwrap();
    let model = GarmentModel::build(&GarmentSpec::with_defaults(Style::Pullover)).unwrap();
    let shape = hang(&model, &Hold::node(node - 1), &HangParams::default()).unwrap();
    for (i, p) in shape.nodes_in_grip.iter().enumerate() {
        let w = shape.world_from_grip * p;
        println!(
            "{:2} {:7.3} {:7.3} {:7.3}   world {:7.3} {:7.3} {:7.3}",
            i + 1,
            p.x,
            p.y,
            p.z,
            w.x,
            w.y,
            w.z
        );
    }
    println!("{:?}", shape.diagnostics);
}
