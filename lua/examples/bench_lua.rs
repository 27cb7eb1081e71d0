//! `cargo run --release -p coal-lua --example bench_lua [ENTITIES] [FRAMES]`: the figures of
//! `coal bench lua`, with allocations counted by a counting global allocator.

#[global_allocator]
static ALLOCATOR: coal_lua::bench::CountingAllocator = coal_lua::bench::CountingAllocator;

fn main() {
    let mut args = std::env::args().skip(1).map(|a| a.parse::<usize>());
    let entities = args.next().and_then(Result::ok).unwrap_or(10_000);
    let frames = args.next().and_then(Result::ok).unwrap_or(200);
    print!("{}", coal_lua::bench::bench_lua(entities, frames));
}
