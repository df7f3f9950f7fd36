#!/usr/bin/env bash
# Runs one cargo-fuzz target (clump, world, tex_dictionary, animation, uv_anim_dict, dmorph_animation) for SECONDS (default
# 300), seeded with the corpus files of its kind up to 256 KiB, linked (never copied) into the
# git-ignored fuzz/corpus/<target>/. Needs a nightly toolchain and cargo-fuzz
# (`cargo install cargo-fuzz`). Crashes land in fuzz/artifacts/<target>/.
set -euo pipefail
cd "$(dirname "$0")/.."
target=${1:?usage: fuzz/run.sh clump|world|tex_dictionary|animation|uv_anim_dict|dmorph_animation [seconds] [jobs]}
seconds=${2:-300}
corpus=${RWKIT_CORPUS:-../shared/corpus}
case $target in
  clump) types="10000000" ;;
  world) types="0b000000" ;;
  tex_dictionary) types="16000000" ;;
  animation) types="1b000000 2b000000" ;;
  uv_anim_dict) types="2b000000" ;;
  dmorph_animation) types="1e000000" ;;
  *) echo "unknown target $target" >&2; exit 2 ;;
esac
seeds=fuzz/corpus/$target
mkdir -p "$seeds"
if [ -d "$corpus" ]; then
  corpus=$(cd "$corpus" && pwd)
  find "$corpus" -type f -size -257k | while read -r f; do
    first=$(head -c 4 "$f" | od -An -tx1 | tr -d ' \n')
    for t in $types; do
      if [ "$first" = "$t" ]; then
        ln -sf "$f" "$seeds/seed-$(echo "$f" | md5sum | cut -c1-16)"
      fi
    done
  done
fi
cargo +nightly fuzz run -O "$target" "$seeds" -- \
  -max_total_time="$seconds" -max_len=262144 -rss_limit_mb=2048 -timeout=5 -print_final_stats=1
