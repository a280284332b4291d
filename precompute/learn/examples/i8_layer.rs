//! Writes, for each layer of an f32 network, a copy of the network whose weights of that layer
//! alone are replaced by their i8 values (still stored as f32): host `compare` on the copies
//! shows which layer's quantization the i8 error comes from.
//!
//! `cargo run --release -p deepwarp-learn --example i8_layer -- NET.dwn PREFIX` writes
//! `PREFIX-L0.dwn`, `PREFIX-L1.dwn`, … (layer 0 the input layer).

use deepwarp_learn::net::{self, LayerWeights, NetFile, WeightKind};
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, input, prefix] = args.as_slice() else {
        return Err("usage: i8_layer NET.dwn PREFIX".into());
    };
    let f32_file = NetFile::read(Path::new(input))?;
    let i8_file = net::requantize(f32_file.clone(), WeightKind::I8)?;
    for (k, layer) in i8_file.layers.iter().enumerate() {
        let values = (0..layer.outputs)
            .flat_map(|o| (0..layer.inputs).map(move |j| (o, j)))
            .map(|(o, j)| layer.weights.value(layer.inputs, o, j) as f32)
            .collect();
        let mut copy = f32_file.clone();
        copy.layers[k].weights = LayerWeights::F32(values);
        copy.write(Path::new(&format!("{prefix}-L{k}.dwn")))?;
    }
    Ok(())
}
