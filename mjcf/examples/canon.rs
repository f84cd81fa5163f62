//! Prints the canonical XML and the structure tree of MJCF files, without building the full
//! `morphogen` CLI: `cargo run --release -p morphogen-mjcf --example canon -- FILE...`.

fn main() -> std::process::ExitCode {
    let mut code = std::process::ExitCode::SUCCESS;
    for path in std::env::args().skip(1) {
        match mjcf::parse_file(&path) {
            Ok(m) => {
                println!("{}", mjcf::write(&m));
                println!("{}", mjcf::structure_tree(&m));
            }
            Err(e) => {
                eprintln!("{e}");
                code = std::process::ExitCode::FAILURE;
            }
        }
    }
    code
}
