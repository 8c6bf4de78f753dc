#[allow(dead_code)]
mod model_cmd;

fn main() {}
