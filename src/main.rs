//! The `grasp-opt` command-line program: parses arguments, calls the library, prints.

fn main() {
    std::process::exit(grasp_opt::cli::main());
}
