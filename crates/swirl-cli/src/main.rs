fn main() { eprintln!("swirl: no commands yet"); std::process::exit(2); }
