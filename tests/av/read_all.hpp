#pragma once
// Every field and luma a source (MvSource, FieldInput) yields, for comparing two reads.
#include "mvnav/image.hpp"
#include "mvnav/motion_field.hpp"

#include <vector>

struct ReadFields {
  std::vector<mvnav::MotionField> fields;
  std::vector<mvnav::GrayImage> lumas;
};

template <class Source>
ReadFields read_all(Source& src) {
  ReadFields r;
  mvnav::MotionField f;
  mvnav::GrayImage luma;
  while (src.next(f, &luma)) {
    r.fields.push_back(f);
    r.lumas.push_back(luma);
  }
  return r;
}
