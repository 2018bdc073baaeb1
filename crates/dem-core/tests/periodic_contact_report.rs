//! Where `Simulation::contacts` puts a contact across a periodic side: `image` is the shift
//! (in box lengths) of `j`'s image that `i` touches, and `point` lies near `i`, on the way
//! to that image. The analyses (hetero-analysis, `PeriodicBox`) rebuild branch vectors from
//! it; `Simulation::periodic` gives them the box.

use dem_core::{Damping, Partner, Periodic, Scene, Simulation};

fn pair(x: [f64; 2]) -> Simulation {
    let (r, overlap) = (0.005, 1e-3);
    let l = r - 0.5 * overlap;
    let mut scene = Scene::new(vec![[x[0], 0.05], [x[1], 0.05]], vec![r, r]);
    scene.periodic = Periodic {
        x: Some([0.0, 0.1]),
        y: None,
    };
    scene.material.friction = 0.0;
    scene.damping = Damping::none();
    // Disks 2 l apart through the side, l = r - overlap / 2 from each centre to the point.
    assert!(((x[0] - x[1]).abs() - (0.1 - 2.0 * l)).abs() < 1e-15);
    let mut sim = Simulation::new(scene).unwrap();
    // Contacts are reported with the forces of a step.
    sim.run(1).unwrap();
    sim
}

#[test]
fn contact_point_across_a_periodic_side_is_near_i_and_image_names_j_s_image() {
    let (r, overlap) = (0.005, 1e-3);
    let l = r - 0.5 * overlap;
    for (x, image) in [([l, 0.1 - l], -1), ([0.1 - l, l], 1)] {
        let sim = pair(x);
        assert_eq!(
            sim.periodic(),
            Periodic {
                x: Some([0.0, 0.1]),
                y: None
            }
        );
        let pos = sim.positions();
        let c = sim.contacts();
        assert_eq!(c.len(), 1);
        let c = c[0];
        assert_eq!((c.i, c.j), (0, Partner::Particle(1)));
        assert_eq!(c.image, [image, 0]);
        // The step moved the disks apart a little: the overlap is the current one.
        assert!(c.overlap > 0.5 * overlap && c.overlap < overlap);
        let l = r - 0.5 * c.overlap;
        // Near i: l from its centre, along the normal towards j's image.
        let arm_i = [c.point[0] - pos[0][0], c.point[1] - pos[0][1]];
        assert!((arm_i[0] - l * c.normal[0]).abs() < 1e-15, "{c:?}");
        assert!(arm_i[1].abs() < 1e-15);
        let image_j = [pos[1][0] + image as f64 * 0.1, pos[1][1]];
        let branch = [image_j[0] - pos[0][0], image_j[1] - pos[0][1]];
        assert!((branch[0] - 2.0 * l * c.normal[0]).abs() < 1e-15);
        assert!(branch[1] == 0.0 && (c.overlap - (2.0 * r - branch[0].abs())).abs() < 1e-15);
        // Seen from j, the point shifted back by the image.
        let arm_j = [
            c.point[0] - image as f64 * 0.1 - pos[1][0],
            c.point[1] - pos[1][1],
        ];
        assert!((arm_j[0] + l * c.normal[0]).abs() < 1e-15);
        // The normal force pushes i away from the image of j.
        assert!(c.force[0] * c.normal[0] < 0.0);
    }
}
