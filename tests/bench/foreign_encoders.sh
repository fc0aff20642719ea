#!/bin/bash
# The foreign-encoder matrix: simulated floor runs encoded by ffmpeg's own encoders (not
# ours), analysed by the default `mvnav-odom FILE` with no flags. Run by hand:
#   tests/bench/foreign_encoders.sh BUILD_DIR OUT_DIR [quick|full] [extra mvnav-odom flags...]
# ENCODERS="mpeg4_bf2 x264_medium": only those encodes; ODOM=: another mvnav-odom build.
# Needs the ffmpeg command (Debian package ffmpeg; tests/bench/README.md). Prints one row per
# run and a summary per encoder; writes OUT_DIR/foreign_encoders.csv.
set -euo pipefail
build=$1; out=$2; mode=${3:-quick}; shift 3 || shift $#
extra=("$@")
sim=$build/tools/mvnav-sim; odom=${ODOM:-$build/tools/mvnav-odom}  # ODOM=: another build to compare
command -v ffmpeg >/dev/null || { echo "needs ffmpeg (apt-get install ffmpeg)" >&2; exit 2; }
mkdir -p "$out"
# name|segment(s)|kind: t translation (error of the distance), r rotation (of the angle),
# a arc (end point error over the path length)
cases=("fwd10|10,0,5|t" "fwd30|30,0,4|t" "rot90|0,30,3|r" "arc15|15,15,6|a")
fpss=(10 30)
encs=("mpeg4|-c:v mpeg4" "mpeg4_4mv|-c:v mpeg4 -flags +mv4" "mpeg4_bf2|-c:v mpeg4 -bf 2"
      "x264_ultrafast|-c:v libx264 -preset ultrafast" "x264_veryfast|-c:v libx264 -preset veryfast"
      "x264_medium|-c:v libx264" "x264_medium_bf0|-c:v libx264 -bf 0" "x264_veryfast_bf0|-c:v libx264 -preset veryfast -bf 0"
      "mpeg2|-c:v mpeg2video")
if [ "$mode" = full ]; then
  cases+=("fwd1|1,0,20|t" "fwd3|3,0,10|t" "fwd50|50,0,3|t" "back20|-20,0,4|t" "rot180|0,45,4|r" "rot360|0,60,6|r"
          "rotr90|0,-30,3|r" "arc30|30,-20,5|a" "arcs|20,15,3 --segment 20,-15,3|a")
fi
csv=$out/foreign_encoders.csv
echo "case,fps,encoder,kind,truth,measured,error_pct,decode_ms,odom_ms" >"$csv.part"
for c in "${cases[@]}"; do
  IFS='|' read -r name seg kind <<<"$c"
  for fps in "${fpss[@]}"; do
    dir=$out/$name-$fps
    if [ ! -s "$dir/truth.csv" ]; then
      rm -rf "$dir"; mkdir -p "$dir/frames"
      # shellcheck disable=SC2086
      "$sim" -q --segment $seg --fps "$fps" --surface carpet --frames-dir "$dir/frames" --truth "$dir/truth.csv.tmp"
      mv "$dir/truth.csv.tmp" "$dir/truth.csv"
    fi
    # truth: path length (cm), final yaw (deg), end point
    read -r tlen tyaw tx ty < <(awk -F, 'NR > 2 { d += sqrt(($3 - px)^2 + ($4 - py)^2) } NR > 1 { px = $3; py = $4; yaw = $5 }
                                         END { printf "%.4f %.4f %.4f %.4f\n", d, yaw, px, py }' "$dir/truth.csv")
    for e in "${encs[@]}"; do
      IFS='|' read -r ename eargs <<<"$e"
      [ -z "${ENCODERS:-}" ] || [[ " $ENCODERS " == *" $ename "* ]] || continue
      vid=$dir/$ename.mp4
      # shellcheck disable=SC2086
      [ -s "$vid" ] || ffmpeg -v error -y -framerate "$fps" -i "$dir/frames/frame_%05d.png" -pix_fmt yuv420p $eargs "$vid"
      t0=$(date +%s%N)
      ffmpeg -v error -threads 1 -flags2 +export_mvs -i "$vid" -f null - 
      t1=$(date +%s%N)
      # A regular file, not /dev/null: an old build (ODOM=) would rename over a device as root.
      summary=$("$odom" "$vid" -o "$out/odom_rows.tmp" "${extra[@]}" 2>&1 >/dev/null | sed -n 1p)
      t2=$(date +%s%N)
      read -r dist ang ex ey < <(sed -E 's/.*distance ([-0-9.]+) cm, angle ([-0-9.]+) deg, end pose x ([-0-9.]+) cm y ([-0-9.]+) cm.*/\1 \2 \3 \4/' <<<"$summary")
      case $kind in
        # signed: a run backwards has a negative distance (its end point behind the start)
        t) truth=$(awk -v l="$tlen" -v x="$tx" 'BEGIN { printf "%.4f", x < 0 ? -l : l }'); meas=$dist
           err=$(awk -v m="$dist" -v t="$truth" 'BEGIN { printf "%.3f", 100 * (m - t) / (t < 0 ? -t : t) }') ;;
        r) truth=$tyaw; meas=$ang; err=$(awk -v m="$ang" -v t="$tyaw" 'BEGIN { printf "%.3f", 100 * (m - t) / (t < 0 ? -t : t) }') ;;
        a) truth=$tlen; meas=$(awk -v x="$ex" -v y="$ey" 'BEGIN { printf "%.2f,%.2f", x, y }' | tr , ' ' | awk '{print $1"/"$2}')
           err=$(awk -v x="$ex" -v y="$ey" -v tx="$tx" -v ty="$ty" -v l="$tlen" 'BEGIN { printf "%.3f", 100 * sqrt((x-tx)^2 + (y-ty)^2) / l }') ;;
      esac
      dms=$(( (t1 - t0) / 1000000 )); oms=$(( (t2 - t1) / 1000000 ))
      echo "$name,$fps,$ename,$kind,$truth,$meas,$err,$dms,$oms" | tee -a "$csv.part"
    done
  done
done
mv "$csv.part" "$csv"
echo "--- per encoder: mean |error| % (translation+rotation), max, arcs max; odom/decode time"
awk -F, 'NR > 1 { e = $7 < 0 ? -$7 : $7; if ($4 != "a" && e > 1) o++; if ($4 == "a" && e > 0.5) a++ }
  END { printf "runs above 1 %%: %d, arcs above 0.5 %% of the path: %d\n", o, a }' "$csv"
awk -F, 'NR > 1 { e = $7 < 0 ? -$7 : $7; k = $3;
  if ($4 != "a") { n[k]++; s[k] += e; if (e > m[k]) m[k] = e } else { if (e > am[k]) am[k] = e }
  dt[k] += $8; ot[k] += $9; all += ($4 != "a") ? e : 0; alln += ($4 != "a") }
  END { for (k in n) printf "%-20s mean %.3f  max %.3f  arc max %.3f  time ratio %.2f\n", k, s[k] / n[k], m[k], am[k], ot[k] / dt[k];
        printf "ALL mean %.3f over %d runs\n", all / alln, alln }' "$csv"
