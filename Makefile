# Shortcuts for the README's quick start.

.PHONY: deps render test

deps:
	@.ci/install-deps

# Render the built-in default scene to default.png.
render: deps
	cargo run --quiet -- render -o default.png

# Every check, as CI runs them.
test:
	.ci/run
