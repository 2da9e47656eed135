# Shortcuts once the system is set up (the quick start uses scripts/*.sh, which
# need nothing but bash on a fresh machine).
.PHONY: demo test build bench clean
build:
	@bash scripts/build.sh
demo:
	@bash scripts/demo.sh
test:
	@bash scripts/test.sh
bench: build
	@for b in build/bin/bench_*; do echo "== $$b"; $$b; done
clean:
	rm -rf build
