#!/bin/bash
# Lenses and mounts: simulated floor runs seen through distorting lenses (50-90 deg HFOV,
# off-centre principal points, a fisheye) and imperfect mounts (yaw, roll, lateral offset,
# pitch error, a nadir camera), encoded by ffmpeg's libx264 and mpeg4 with their defaults
# (B-frames included), analysed by mvnav-odom three ways: uncalibrated (the nominal view
# angles and mount), calibrated (the lens' camera_info / the true mount) and, when
# mvnav-calibrate is built, self-calibrated (its estimate from a 1 m straight drive and a
# turn in place, from the nominal setup). Run by hand:
#   tests/bench/lens_mounts.sh BUILD_DIR OUT_DIR [quick|full]
# Needs ffmpeg (tests/bench/README.md). Writes OUT_DIR/lens_mounts.csv and prints a summary.
set -euo pipefail
build=$1; out=$2; mode=${3:-quick}
here=$(cd "$(dirname "$0")" && pwd)
sim=$build/tools/mvnav-sim; odom=$build/tools/mvnav-odom; calib=$build/tools/mvnav-calibrate
command -v ffmpeg >/dev/null || { echo "needs ffmpeg (apt-get install ffmpeg)" >&2; exit 2; }
mkdir -p "$out"
lens=$here/lenses
# name|mvnav-sim camera flags (the truth)|nominal flags (what a user would give without calibration)|calibrated flags
cams=(
  "lens60|--camera-info $lens/lens60.yaml --pitch-deg 30|--hfov-deg 60 --vfov-deg 46.74 --pitch-deg 30|--camera-info $lens/lens60.yaml --pitch-deg 30"
  "lens75|--camera-info $lens/lens75.yaml --pitch-deg 38|--hfov-deg 75 --vfov-deg 59.74 --pitch-deg 38|--camera-info $lens/lens75.yaml --pitch-deg 38"
  "mount|--yaw-deg 2 --roll-deg 1.5 --lateral-offset-cm 3 --height-cm 33 --axis-distance-cm 95||--yaw-deg 2 --roll-deg 1.5 --lateral-offset-cm 3 --height-cm 33 --axis-distance-cm 95"
  "nadir|--pitch-deg 90 --height-cm 12 --hfov-deg 60 --vfov-deg 46.8 --offset-cm 10|--pitch-deg 90 --height-cm 12 --hfov-deg 60 --vfov-deg 46.8 --offset-cm 10|--pitch-deg 90 --height-cm 12 --hfov-deg 60 --vfov-deg 46.8 --offset-cm 10"
)
if [ "$mode" = full ]; then
  cams+=(
    "lens50|--camera-info $lens/lens50.yaml --pitch-deg 25|--hfov-deg 50 --vfov-deg 38.48 --pitch-deg 25|--camera-info $lens/lens50.yaml --pitch-deg 25"
    "fisheye90|--camera-info $lens/fisheye90.yaml --pitch-deg 45|--hfov-deg 90 --vfov-deg 73.64 --pitch-deg 45|--camera-info $lens/fisheye90.yaml --pitch-deg 45"
    "yaw+3|--yaw-deg 3||--yaw-deg 3" "yaw-3|--yaw-deg -3||--yaw-deg -3"
    "roll+3|--roll-deg 3||--roll-deg 3" "roll-3|--roll-deg -3||--roll-deg -3"
    "lat+3|--lateral-offset-cm 3||--lateral-offset-cm 3" "lat-3|--lateral-offset-cm -3||--lateral-offset-cm -3"
    "pitch-2|--axis-distance-cm 88.5||--axis-distance-cm 88.5"
    "lens60mount|--camera-info $lens/lens60.yaml --pitch-deg 31 --yaw-deg -3 --roll-deg -2 --lateral-offset-cm -2.5|--camera-info $lens/lens60.yaml --pitch-deg 30|--camera-info $lens/lens60.yaml --pitch-deg 31 --yaw-deg -3 --roll-deg -2 --lateral-offset-cm -2.5"
  )
fi
# name|segments|kind: t translation (error of the distance), r rotation (of the angle), a path (end point error over the path length)
cases=("fwd100|20,0,5|t" "rot180|0,30,6|r" "arc|20,15,6|a" "L|20,0,5 --segment 0,30,3 --segment 20,0,5|a")
[ "$mode" = full ] && cases+=("square4m|20,0,5 --segment 0,30,3 --segment 20,0,5 --segment 0,30,3 --segment 20,0,5 --segment 0,30,3 --segment 20,0,5 --segment 0,30,3|a"
                              "back|-15,0,4|t" "rotr90|0,-30,3|r")
encs=("x264|-c:v libx264" "mpeg4|-c:v mpeg4")
fps=10
csv=$out/lens_mounts.csv
echo "camera,case,encoder,setup,kind,truth,measured,error_pct,heading_err_deg" >"$csv.part"
render() {  # dir, sim camera flags, segments
  local dir=$1 cam=$2 seg=$3
  if [ ! -s "$dir/truth.csv" ]; then
    rm -rf "$dir"; mkdir -p "$dir/frames"
    # shellcheck disable=SC2086
    "$sim" -q --segment $seg --fps "$fps" --surface carpet $cam --frames-dir "$dir/frames" --truth "$dir/truth.csv.tmp"
    mv "$dir/truth.csv.tmp" "$dir/truth.csv"
  fi
}
encode() {  # dir, name, ffmpeg args
  # shellcheck disable=SC2086
  [ -s "$1/$2.mp4" ] || ffmpeg -v error -y -framerate "$fps" -i "$1/frames/frame_%05d.png" -pix_fmt yuv420p $3 "$1/$2.mp4"
}
for cm in "${cams[@]}"; do
  IFS='|' read -r cname simflags nominal calibrated <<<"$cm"
  setups=("uncalibrated|$nominal" "calibrated|$calibrated")
  if [ -x "$calib" ] && [ "$cname" != nadir ]; then
    # The self-calibration drives: 1 m straight and a turn in place, x264 defaults.
    render "$out/$cname/calib_straight" "$simflags" "20,0,5"
    render "$out/$cname/calib_turn" "$simflags" "0,30,6"
    encode "$out/$cname/calib_straight" x264 "-c:v libx264"
    encode "$out/$cname/calib_turn" x264 "-c:v libx264"
    lensflag=$(grep -o -- '--camera-info [^ ]*' <<<"$calibrated" || true)
    # shellcheck disable=SC2086
    if "$calib" --straight "$out/$cname/calib_straight/x264.mp4" --distance-cm 100 --turn "$out/$cname/calib_turn/x264.mp4" \
         $lensflag -o "$out/$cname/selfcal.toml" >"$out/$cname/selfcal.log" 2>&1; then
      setups+=("self-calibrated|--config $out/$cname/selfcal.toml")
    else
      echo "$cname: mvnav-calibrate refused: $(tail -1 "$out/$cname/selfcal.log")" >&2
    fi
  fi
  for c in "${cases[@]}"; do
    IFS='|' read -r name seg kind <<<"$c"
    dir=$out/$cname/$name
    render "$dir" "$simflags" "$seg"
    read -r tlen tyaw tx ty < <(awk -F, 'NR > 2 { d += sqrt(($3 - px)^2 + ($4 - py)^2) } NR > 1 { px = $3; py = $4; yaw = $5 }
                                         END { printf "%.4f %.4f %.4f %.4f\n", d, yaw, px, py }' "$dir/truth.csv")
    for e in "${encs[@]}"; do
      IFS='|' read -r ename eargs <<<"$e"
      encode "$dir" "$ename" "$eargs"
      for su in "${setups[@]}"; do
        IFS='|' read -r sname sflags <<<"$su"
        # shellcheck disable=SC2086
        summary=$("$odom" "$dir/$ename.mp4" $sflags -o "$out/odom_rows.tmp" 2>&1 >/dev/null | sed -n 1p)
        read -r dist ang ex ey eyaw < <(sed -E 's/.*distance ([-0-9.]+) cm, angle ([-0-9.]+) deg, end pose x ([-0-9.]+) cm y ([-0-9.]+) cm yaw ([-0-9.]+) deg.*/\1 \2 \3 \4 \5/' <<<"$summary")
        herr=$(awk -v a="$ang" -v t="$tyaw" 'BEGIN { printf "%.3f", a - t }')
        case $kind in
          t) truth=$(awk -v l="$tlen" -v x="$tx" 'BEGIN { printf "%.4f", x < 0 ? -l : l }'); meas=$dist
             err=$(awk -v m="$dist" -v t="$truth" 'BEGIN { printf "%.3f", 100 * (m - t) / (t < 0 ? -t : t) }') ;;
          r) truth=$tyaw; meas=$ang; err=$(awk -v m="$ang" -v t="$tyaw" 'BEGIN { printf "%.3f", 100 * (m - t) / (t < 0 ? -t : t) }') ;;
          a) truth=$tlen; meas="$ex/$ey"
             err=$(awk -v x="$ex" -v y="$ey" -v tx="$tx" -v ty="$ty" -v l="$tlen" 'BEGIN { printf "%.3f", 100 * sqrt((x-tx)^2 + (y-ty)^2) / l }') ;;
        esac
        echo "$cname,$name,$ename,$sname,$kind,$truth,$meas,$err,$herr" | tee -a "$csv.part"
      done
    done
  done
done
mv "$csv.part" "$csv"
echo "--- per camera and setup: mean |error| % over translation+rotation runs, max; worst path end %; worst heading error deg"
awk -F, 'NR > 1 { e = $8 < 0 ? -$8 : $8; h = $9 < 0 ? -$9 : $9; k = $1 " " $4;
  if ($5 != "a") { n[k]++; s[k] += e; if (e > m[k]) m[k] = e } else if (e > am[k]) am[k] = e;
  if (h > hm[k]) hm[k] = h }
  END { for (k in n) printf "%-32s mean %.3f  max %.3f  path max %.3f  heading max %.3f\n", k, s[k] / n[k], m[k], am[k], hm[k] }' "$csv" | sort
