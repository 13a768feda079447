#!/usr/bin/env bash
# The fuzzers' seed inputs, made from cases/ with the lfm program: SEEDS/NAME/ for every target
# of ref/fuzz/fuzz_targets.cpp. The committed corpus is these seeds and what libFuzzer found
# from them, minimized with -merge=1 (ref/fuzz/run_fuzzers.sh).
#   ref/fuzz/make_seeds.sh build/lfm SEEDS
set -euo pipefail
[ $# -eq 2 ] || { echo "usage: $0 LFM SEEDS" >&2; exit 2; }
LFM=$(realpath "$1")
SEEDS=$2
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
mkdir -p "$SEEDS"
for t in mesh_obj mesh_off mesh_ply calibration case_json bundle_manifest lfr lfmat matrix_text kit_manifest \
         draw_list draw_list_file; do
  mkdir -p "$SEEDS/$t"
done

# Meshes: the small case meshes as OBJ, and the same as text OFF, COFF, binary OFF and
# ASCII / binary PLY (both byte orders), written by python3 from the OBJ's v and f lines.
for m in single-triangle cube occluder; do
  cp "$ROOT/cases/meshes/$m.obj" "$SEEDS/mesh_obj/$m.obj"
  python3 - "$ROOT/cases/meshes/$m.obj" "$SEEDS" "$m" <<'EOF'
import struct, sys
src, out, name = sys.argv[1:]
v, f = [], []
for line in open(src):
    t = line.split()
    if t and t[0] == 'v': v.append([float(x) for x in t[1:4]])
    if t and t[0] == 'f': f.append([int(x.split('/')[0]) - 1 for x in t[1:]])
def text_off(head, colour):
    s = head + '\n# from cases/meshes/%s.obj\n%d %d 0\n' % (name, len(v), len(f))
    s += ''.join('%r %r %r\n' % tuple(p) for p in v)
    s += ''.join('%d %s%s\n' % (len(p), ' '.join(map(str, p)), ' 0.5 0.5 0.5' if colour else '') for p in f)
    return s.encode()
open('%s/mesh_off/%s.off' % (out, name), 'wb').write(text_off('OFF', False))
open('%s/mesh_off/%s-coff.off' % (out, name), 'wb').write(text_off('COFF', True))
b = b'OFF BINARY\n' + struct.pack('>3i', len(v), len(f), 0)
b += b''.join(struct.pack('>3f', *p) for p in v)
b += b''.join(struct.pack('>i', len(p)) + struct.pack('>%di' % len(p), *p) for p in f)
open('%s/mesh_off/%s-binary.off' % (out, name), 'wb').write(b)
def ply(fmt):
    h = 'ply\nformat %s 1.0\ncomment from cases/meshes/%s.obj\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\nelement face %d\nproperty list uchar int vertex_indices\nend_header\n' % (fmt, name, len(v), len(f))
    if fmt == 'ascii':
        return (h + ''.join('%r %r %r\n' % tuple(p) for p in v) + ''.join('%d %s\n' % (len(p), ' '.join(map(str, p))) for p in f)).encode()
    e = '<' if fmt == 'binary_little_endian' else '>'
    d = b''.join(struct.pack(e + '3f', *p) for p in v)
    d += b''.join(struct.pack(e + 'B', len(p)) + struct.pack(e + '%di' % len(p), *p) for p in f)
    return h.encode() + d
for fmt, suffix in (('ascii', ''), ('binary_little_endian', '-le'), ('binary_big_endian', '-be')):
    open('%s/mesh_ply/%s%s.ply' % (out, name, suffix), 'wb').write(ply(fmt))
EOF
done

# Case files, and calibration.txt of the single-triangle capture.
cp "$ROOT"/cases/single-triangle.json "$ROOT"/cases/cube.json "$ROOT"/cases/cube-adaptive.json \
   "$ROOT"/cases/occluder.json "$SEEDS/case_json/"
"$LFM" capture "$ROOT/cases/single-triangle.json" --out "$WORK/cap" > /dev/null
cp "$WORK/cap/calibration.txt" "$SEEDS/calibration/single-triangle.txt"
head -n 8 "$WORK/cap/calibration.txt" > "$SEEDS/calibration/one-camera.txt"

# Bundle manifests: version 1 (single-triangle, cube) and version 2 (cube-adaptive); version 3
# (single-triangle compressed, BC1 and VQ; cube-adaptive, BC1) as compact manifests, each followed by its arrays
# file, manifest_arrays.bin: the target splits an input at that file's magic.
for c in single-triangle cube cube-adaptive; do
  "$LFM" process "$ROOT/cases/$c.json" --out "$WORK/b-$c" > /dev/null
  cp "$WORK/b-$c/manifest.json" "$SEEDS/bundle_manifest/$c.json"
done
"$LFM" compress "$WORK/b-single-triangle" --compress bc1 --compact-manifest --out "$WORK/c-bc1" > /dev/null
"$LFM" compress "$WORK/b-single-triangle" --compress vq --vq-codebook 4 --compact-manifest --out "$WORK/c-vq" > /dev/null
for m in bc1 vq; do
  cat "$WORK/c-$m/manifest.json" "$WORK/c-$m/manifest_arrays.bin" > "$SEEDS/bundle_manifest/single-triangle-$m-compact"
done
# An adaptive one: per-owner ranks, one-byte arrays, frames derived.
"$LFM" compress "$WORK/b-cube-adaptive" --compress bc1 --out "$WORK/c-adaptive" > /dev/null
cat "$WORK/c-adaptive/manifest.json" "$WORK/c-adaptive/manifest_arrays.bin" > "$SEEDS/bundle_manifest/cube-adaptive-bc1-compact"

# A resampled light field and two of its matrices (single-triangle, small maps: 8x8 views).
"$LFM" resample "$ROOT/cases/single-triangle.json" --out "$WORK/r" --keep-intermediate --sizes 8 --view-res 8 > /dev/null
cp "$WORK/r/resampled.lfr" "$SEEDS/lfr/single-triangle.lfr"
cp "$WORK/r/matrices/vertex_00000.lfmat" "$SEEDS/lfmat/single-triangle-vertex.lfmat"
"$LFM" resample "$ROOT/cases/single-triangle.json" --out "$WORK/rt" --keep-intermediate --sizes 8 --view-res 8 \
  --triangle-centred > /dev/null
cp "$(find "$WORK/rt" -name '*.lfmat' | sort | head -n 1)" "$SEEDS/lfmat/single-triangle-triangle.lfmat"
cp "$ROOT"/cases/matrices/*.txt "$SEEDS/matrix_text/"

# A kit of the single-triangle case alone, and its frame as a draw list.
mkdir -p "$WORK/cases/meshes"
cp "$ROOT/cases/single-triangle.json" "$WORK/cases/"
cp "$ROOT/cases/meshes/single-triangle.obj" "$WORK/cases/meshes/"
"$LFM" conform export --out "$WORK/kit" --cases-dir "$WORK/cases" > /dev/null
cp "$WORK/kit/manifest.json" "$SEEDS/kit_manifest/single-triangle.json"
# Draw lists: two of glcheck's random scenes as .drawlist files (a bundle's frame holds every
# atlas: 119 KB for single-triangle, too slow to mutate). The wire format's corpus grows from
# nothing: its inputs are what libFuzzer found.
for n in 1 5; do
  "$LFM" glcheck --export-scene $n "$WORK/scenes" > /dev/null
done
cp "$WORK"/scenes/*.drawlist "$SEEDS/draw_list_file/"
echo "seeds in $SEEDS:"
for d in "$SEEDS"/*/; do echo "  $(basename "$d"): $(ls "$d" | wc -l) files"; done
