// Writes the inputs the tool tests feed to mvnav-* (a ctest fixture):
//   good.mp4 (mpeg4), truncated.mp4, damaged_h263.avi, hevc.mkv, mjpeg.avi, text.mp4, empty.mp4
#include "test_media.hpp"

#include <cstdio>
#include <fstream>
#include <string>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_test_media OUTDIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  try {
    mvnav::testing::write_test_video(dir + "/good.mp4", "mpeg4", 160, 128, 20);
    mvnav::testing::write_truncated_copy(dir + "/good.mp4", dir + "/truncated.mp4", 0.6);
    mvnav::testing::write_test_video(dir + "/good.avi", "mpeg4", 160, 128, 20);
    mvnav::testing::write_truncated_copy(dir + "/good.avi", dir + "/truncated.avi", 0.5);
    mvnav::testing::write_test_video(dir + "/good_h263.avi", "h263", 176, 144, 10);
    mvnav::testing::write_damaged_avi_copy(dir + "/good_h263.avi", dir + "/damaged_h263.avi", 4);
    mvnav::testing::write_test_video(dir + "/hevc.mkv", "libx265", 160, 128, 5);
    mvnav::testing::write_test_video(dir + "/mjpeg.avi", "mjpeg", 160, 128, 5);
    std::ofstream(dir + "/text.mp4") << "hello, this is not a video\n";
    std::ofstream(dir + "/empty.mp4").close();
    std::ofstream(dir + "/bad.csv") << "frame,time_s,type,source,w,h,dst_x,dst_y,motion_x,motion_y,motion_scale,src_x,"
                                       "src_y,frame_w,frame_h\n0,0,P,-1,16,16,8,8,zz,0,4,8,8,320,240\n";
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_test_media: %s\n", e.what());
    return 1;
  }
  return 0;
}
