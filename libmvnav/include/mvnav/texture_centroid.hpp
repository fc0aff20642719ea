#pragma once
/// @file texture_centroid.hpp  Where in its block a motion vector measures the motion.
///
/// A block matcher finds the one displacement that best aligns the whole block. On a floor
/// seen in perspective the motion varies across the block (a forward step moves the bottom
/// row of a 16 px block ~1.6 px further than its top row at 10 px of motion), and the match
/// follows the block's texture: a brick block whose only strong edge is a mortar line 6 px
/// below the centre reports the motion of that line. To first order (the Lucas-Kanade
/// linearisation of the matching cost) the displacement along u is the motion at the
/// centroid of the block's squared u-gradients, and along v at the centroid of its squared
/// v-gradients. compute_texture_centroids() gives each vector that offset from its block's
/// centre, from the current picture (the one whose blocks were matched), so that an estimator
/// can compare the vector with the motion predicted at that point instead of at the centre.
/// A block's texture is finer, so weighs more, on its far side, where the motion is smaller:
/// the centroid moves there. Integer sums, 16 columns at a time with SSE2 or AVX2 on x86-64
/// (a portable loop elsewhere, same sums). Accuracy and cost: docs/decisions.md.
#include "mvnav/export.hpp"
#include "mvnav/image.hpp"
#include "mvnav/motion_field.hpp"

namespace mvnav {

/// Fills field.mutable_centroids() with one offset per vector: the squared-gradient centroid
/// of the vector's block (w x h around dst_x, dst_y, clipped to the picture) relative to the
/// block centre, px, per axis; 0 on an axis whose block has (almost) no gradient along it.
/// `luma`: the current picture (plane 0 is used; its size must equal the field's frame size).
/// Gradients are central differences (one-sided at the picture border). Vectors whose block
/// centre lies above row `top_v_px` (outside an estimator's evaluated area) get 0 without
/// being computed. Pure; throws ConfigError when the picture size differs from the field's
/// or plane 0 is missing.
MVNAV_API void compute_texture_centroids(const ImageView& luma, MotionField& field, int top_v_px = 0);

}  // namespace mvnav
