#!/bin/sh
# scripts/install-deps sized to the job: without --test (./dev.sh run, on a board too) it
# installs what building and running need and no test tool (no QEMU, clang, cross compiler,
# mmdebstrap); with --test those too. apt-get and sudo are stand-ins here that only write
# down what they were asked. Usage: install_deps_test.sh SOURCE_DIR.
set -eu
source_dir=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir "$work/bin"
printf '#!/bin/sh\necho "$*" >>"%s/asked"\n' "$work" >"$work/bin/apt-get"
printf '#!/bin/sh\nexec "$@"\n' >"$work/bin/sudo"
chmod +x "$work/bin/apt-get" "$work/bin/sudo"
asked() {  # asked ARGS...: the install line install-deps gives apt-get
    rm -f "$work/asked"
    PATH="$work/bin:$PATH" sh "$source_dir/scripts/install-deps" "$@" >/dev/null
    grep ' install ' "$work/asked"
}
run=$(asked)
for tool in qemu-system-x86 qemu-system-arm clang g++-aarch64-linux-gnu mmdebstrap assimp-testmodels libgtest-dev; do
    case " $run " in *" $tool "*) echo "FAIL: install-deps (for ./dev.sh run) installs $tool"; exit 1 ;; esac
done
for needed in cmake libopenimageio-dev libassimp-dev libgpiod-dev libegl-dev; do
    case " $run " in *" $needed "*) ;; *) echo "FAIL: install-deps lacks $needed"; exit 1 ;; esac
done
test=$(asked --test)
for tool in qemu-system-x86 qemu-system-arm clang mmdebstrap libgtest-dev cmake; do
    case " $test " in *" $tool "*) ;; *) echo "FAIL: install-deps --test lacks $tool"; exit 1 ;; esac
done
if PATH="$work/bin:$PATH" sh "$source_dir/scripts/install-deps" --bogus 2>/dev/null; then
    echo "FAIL: install-deps took an unknown flag"; exit 1
fi
echo "install-deps: $(echo "$run" | wc -w) words to run, $(echo "$test" | wc -w) with --test, no test tool without it"
