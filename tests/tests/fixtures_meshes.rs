//! The checked-in meshes are exactly what their documented commands generate
//! (`fixtures/meshes/README.md`): catches a fixture that drifted from the generator.

use deepwarp_fem::mesh::{self, generate};
use deepwarp_tests::fixture;

#[test]
fn training_beam_fixture_matches_its_command() {
    let read = mesh::read(&fixture("meshes/beam.msh")).expect("fixture reads");
    let made = generate::beam([6.0, 1.0, 1.0], [27, 4, 4]);
    assert_eq!(read.tet_count(), 2592);
    assert_eq!(read.node_count(), 700);
    assert_eq!(
        read, made,
        "fixtures/meshes/beam.msh differs from `deepwarp mesh beam --size 6,1,1 --cells 27,4,4`"
    );
}
