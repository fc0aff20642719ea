#include "cliff_pictures.hpp"

#include "flag_group.hpp"
#include "picture_files.hpp"

namespace mvnav::tools {

void add_cliff_picture_flags(CLI::App& app, CliffPictureFlags& f) {
  const std::string group = "Pictures";
  const FlagGroup g(app, group);
  g.add("--overlay", f.overlay, R"(write the input video with the analysis drawn on it (macroblock grid, vectors
      coloured by vote, the 3x5 patches shaded by validity with their values, the WATCHING/WARNING/PANIC bars, state
      and reason) to this file (.mp4/.mkv/.avi). Painted on a separate thread: never delays a decision; frames it
      cannot keep up with are left out and counted (add --realtime to paint every frame of a file))");
  add_snapshot_flags(app, f, group);
  g.with_default("--overlay-scale", f.overlay_scale, R"(upscale factor of overlay and snapshots (0 = auto: about 640
      px wide))")
      ->check(CLI::Range(0, 8));
}

viz::CliffPictureParams picture_params(const CliffPictureFlags& f) {
  viz::CliffPictureParams p;
  p.video = !f.overlay.empty();
  p.snapshots = f.snapshots;
  p.snapshot_every = f.snapshot_every;
  p.style.scale = f.overlay_scale;
  return p;
}

std::unique_ptr<viz::PictureSink> picture_files(const CliffPictureFlags& f, const std::string& input_path,
                                                double frame_rate_hz) {
  return std::make_unique<PictureFiles>(f, input_path, f.overlay, frame_rate_hz);
}

}  // namespace mvnav::tools
