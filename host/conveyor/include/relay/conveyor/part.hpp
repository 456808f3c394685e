#pragma once

// One part as the overhead camera sees it: the region properties of its foreground blob, in image
// pixels (u right, v down; pixel centres at integer coordinates, as OpenCV counts them). Plain
// data without OpenCV types so that the tracker and the cell's consumers need no OpenCV.
#include <string_view>

namespace relay::conveyor {

struct PixelBox {
  int u_px = 0;  // left column
  int v_px = 0;  // top row
  int width_px = 0;
  int height_px = 0;
};

enum class PartShape {
  kPart,       // area within the expected part's tolerance (or a partial part at the border)
  kMerged,     // larger than one part: parts touching each other, or a foreign object
  kIrregular,  // area of one part but elongated: not a square part
};

std::string_view to_string(PartShape shape);

struct Part {
  // Centroid of the hole-filled blob, from its image moments m10/m00, m01/m00. Sub-pixel, to what
  // a binary mask resolves: a straight edge along a pixel row moves in whole pixels, so an
  // axis-aligned part is placed within 0.5 px, a turned one within about 0.15 px (before the
  // background model's own errors).
  double u_px = 0.0;
  double v_px = 0.0;
  PixelBox box;
  int area_px = 0;  // m00 of the hole-filled blob
  // Edge direction of the square in [-45, 45) degrees, positive turning +u towards +v (clockwise
  // on the screen). A square looks the same every 90 degrees, so this is its angle modulo 90.
  // Taken from the fourth-order central moments: the second-order ones of a square are the same in
  // every direction and carry no angle at all.
  double orientation_deg = 0.0;
  // Strength of the four-fold pattern the orientation is read from, relative to a filled square
  // of the same area: about 1 for a square, near 0 for a disc (whose orientation is noise); ragged
  // blobs can exceed 1.
  double squareness = 0.0;
  // sqrt(major / minor eigenvalue) of the second-order central moments: 1 for a square, 2 for two
  // squares side by side.
  double elongation = 1.0;
  // The blob touches the image border: part of the part is outside, so the centroid is biased
  // towards the inside and the area is short.
  bool partial = false;
  PartShape shape = PartShape::kPart;
};

}  // namespace relay::conveyor
