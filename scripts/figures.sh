#!/usr/bin/env bash
# Regenerate the committed figures docs/figures/*.png from the configs (docs/reproduction.md).
#
#   scripts/figures.sh [NAME ...]     NAME in: fig2 fig3 fig5 fig6 criticality fig4-orbits
#                                     fig5-orbits (default: all)
#
# Builds the release binary, runs each config into target/figures/<name>/ (with --resume, so
# an interrupted call continues and a complete dataset is reused; delete target/figures/ after
# changing a config), draws the figure into docs/figures/<name>.png and, when a Python with
# Pillow is available ($PYTHON, default .venv/bin/python; the scripts/examples venv has it),
# reduces it to a 64-colour PNG as committed. fig5 is drawn with the Hopf points and their
# criticality from configs/fig5-hopf.toml (same gains and delay), run with it; fig4-orbits and
# fig5-orbits are drawn over fig5's simulated amplitudes, so fig5 is run first for them.
#
# Cost (docs/reproduction.md): fig3's 900 jobs take seconds; fig2 (9 Hopf-curve jobs) and
# fig6 (one 750-unit simulation) are smaller; fig5 (11 gains x 118 runs) took 7.7 s even with
# the debug build on one thread (fig5-hopf 0.07 s in release); criticality (18 150 jobs)
# 17.1 s in release on 2 shared cores (47.7 s under a heavier load); fig4-orbits (2 branches)
# about 25 s and fig5-orbits (11 branches) about 70 s of CPU in release.
# This script and `stickslip plot ... --out docs/figures/...` are the only documented
# commands that write into docs/figures/.
set -euo pipefail
cd "$(dirname "$0")/.."

all=(fig2 fig3 fig5 fig6 criticality fig4-orbits fig5-orbits)
names=("$@")
[ ${#names[@]} -eq 0 ] && names=("${all[@]}")
for n in "${names[@]}"; do
    case " ${all[*]} " in
        *" $n "*) ;;
        *) echo "figures.sh: unknown figure '$n' (one of: ${all[*]})" >&2; exit 2 ;;
    esac
done
# the orbit branches are drawn over fig5's simulations
need() {   # need NAME DEP: put DEP first if NAME is asked for and DEP is not
    case " ${names[*]} " in
        *" $1 "*) case " ${names[*]} " in *" $2 "*) ;; *) names=("$2" "${names[@]}") ;; esac ;;
    esac
}
need fig4-orbits fig5
need fig5-orbits fig5

cargo build --release --quiet --bin stickslip
bin=target/release/stickslip
data=target/figures
mkdir -p "$data" docs/figures
py="${PYTHON:-.venv/bin/python}"

run() {   # run CONFIG NAME: exit code 1 (some failed rows) is data, 2 and above is an error
    local code=0
    "$bin" run "$1" --out "$data/$2" --resume || code=$?
    if [ "$code" -ge 2 ]; then
        echo "figures.sh: stickslip run $1 failed (exit $code)" >&2
        exit 1
    fi
    [ "$code" -eq 0 ] || echo "figures.sh: $2 has failed rows (see stickslip inspect $data/$2)" >&2
}

shrink() {   # the committed PNGs are quantised to 64 colours (the raw ones are 80-380 kB)
    if [ -x "$py" ] && "$py" -c "import PIL" 2>/dev/null; then
        "$py" -c 'import sys; from PIL import Image
p = sys.argv[1]; Image.open(p).convert("RGB").quantize(colors=64).save(p, optimize=True)' "$1"
    else
        echo "figures.sh: no Python with Pillow at $py: $1 left unquantised" >&2
    fi
}

for n in "${names[@]}"; do
    run "configs/$n.toml" "$n"
    case "$n" in
        fig5)
            run configs/fig5-hopf.toml fig5-hopf
            "$bin" plot "$data/fig5" --with "$data/fig5-hopf" --out docs/figures/fig5.png
            ;;
        fig4-orbits | fig5-orbits)
            "$bin" plot "$data/$n" --with "$data/fig5" --out "docs/figures/$n.png" ;;
        *) "$bin" plot "$data/$n" --out "docs/figures/$n.png" ;;
    esac
    shrink "docs/figures/$n.png"
    echo "docs/figures/$n.png"
done
