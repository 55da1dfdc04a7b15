# The two commands of the README's quick start, and what they are made of.

.PHONY: deps render test

deps:
	@.ci/install-deps

# Render the built-in default scene to default.png.
render: deps
	cargo run --quiet -- render -o default.png

# Every check: formatting, clippy, the test suite (GPU tests run on lavapipe under the
# Khronos validation layer), the docs without warnings, and a build of the benches.
test: deps
	cargo fmt --check
	cargo clippy --all-targets -- -D warnings
	cargo test
	RUSTDOCFLAGS="-D warnings" cargo doc --no-deps
	cargo bench --no-run

