//! Prints the JSON Schema of `plan.json`:
//! `cargo run -p vtt-mpt --example plan_schema > docs/plan.schema.json`.

fn main() {
    print!("{}", vtt_mpt::plan_file::plan_schema());
}
