#!/bin/bash
# A stroke save's cost, as the studio pays it.
#   bash tools/studio/bench_save.sh [build/bin/hairgraph] [N]
# A studio over a fresh copy of samples/bob; N saves of view
# 045's strokes (same pixels, different bytes each time, so every save reruns segment[045]).
# Prints per save: wall time seen by curl and the server's CPU time (utime+stime, /proc).
src="$(cd "$(dirname "$0")/../.." && pwd)"
H=${1:-$src/build/bin/hairgraph}; N=${2:-5}; D=$(mktemp -d)
cp -r "$src/samples/bob" $D/bob
python3 - "$D" "$N" <<'PY'
import sys, struct, zlib
d, n = sys.argv[1], int(sys.argv[2]); a = open(d + '/bob/045.strokes.png', 'rb').read()
for i in range(1, n + 1):
    t = b'Comment\0bench%d' % i
    c = struct.pack('>I', len(t)) + b'tEXt' + t + struct.pack('>I', zlib.crc32(b'tEXt' + t))
    open(d + '/v%d.png' % i, 'wb').write(a[:-12] + c + a[-12:])
PY
$H studio --capture $D/bob --port 0 --out $D/out --cache $D/cache --jobs 2 > $D/stdout 2>$D/stderr &
PID=$!
for i in $(seq 100); do grep -q 'http://' $D/stdout && break; sleep 0.2; done
URL=$(grep -o 'http://127.0.0.1:[0-9]*' $D/stdout | head -1)
cpu() { awk '{print $14+$15}' /proc/$PID/stat; }
TCK=$(getconf CLK_TCK)
for i in $(seq $N); do
  c0=$(cpu)
  w=$(curl -s -o $D/resp.json -w '%{time_total}' -X PUT -H 'X-Hairgraph-Studio: 1' --data-binary @$D/v$i.png $URL/api/views/045/strokes)
  c1=$(cpu)
  echo "save $i: wall ${w}s server cpu $(echo "scale=2; ($c1-$c0)/$TCK" | bc)s ran=$(python3 -c "import json;print(json.load(open('$D/resp.json')).get('ran'))")"
done
echo "mask: $(sha256sum < $D/out/stages/masks/045.png | cut -c1-16)"
kill $PID; wait $PID 2>/dev/null; rm -rf $D
