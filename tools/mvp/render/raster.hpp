#pragma once
// Small drawing primitives for the tool's pictures, on 8-bit RGB images (Image8 with 3
// channels): filled discs, rings, lines and rectangles with alpha blending and anti-aliased
// edges, a near-warm colour map, a fixed class palette and a built-in 5x9 bitmap font.
//
// Coordinates are continuous pixel coordinates with the convention of the projection
// (mvp::StandardPixels): pixel (i, j) is column i, row j and covers [i, i+1) x [j, j+1), so
// its centre is (i + 0.5, j + 0.5) and a projected uv can be drawn as it is. Shapes are
// rasterised by the distance d from each pixel centre to the shape's ideal outline: the pixel
// gets coverage clamp(half_width + 0.5 - d, 0, 1), times alpha, blended over what is there
// (out = old + coverage * (new - old), rounded to nearest). A pixel that lies well inside a
// shape therefore gets exactly the shape's colour when alpha = 1. Everything is clipped to the
// image: no primitive ever writes outside the pixel buffer, whatever its arguments (NaN or
// infinite coordinates draw nothing).
//
// Every function that draws throws mvp::Error if the image is not a 3-channel image whose
// buffer matches width * height * 3. Output code, not a hot path: nothing here is tuned
// beyond touching only the pixels a shape can cover.
#include <array>
#include <cstdint>
#include <string_view>

#include "app/image_io.hpp"

namespace mvp::tools {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb&, const Rgb&) = default;
};

// A width x height RGB image filled with `fill`. Throws for a non-positive size.
Image8 make_canvas(int width, int height, Rgb fill);

// The image as RGB (grey replicated, alpha dropped: pictures are opaque), every channel scaled
// by `brightness` in [0, 1] and rounded. Throws for channels outside 1..4, a buffer that does
// not match the size, or brightness outside [0, 1].
Image8 to_rgb(const Image8& image, float brightness = 1.0f);

// The colour of pixel (x, y); throws outside the image (for tests and legends).
Rgb pixel_at(const Image8& image, int x, int y);

// Blends one pixel; does nothing outside the image or for alpha <= 0 (alpha >= 1 replaces).
void blend_pixel(Image8& image, int x, int y, Rgb colour, float alpha = 1.0f);

// Linear mix a + t * (b - a) per channel, t clamped to [0, 1], rounded.
Rgb mix(Rgb a, Rgb b, float t);

// Fills the half-open pixel rectangle [x0, x1) x [y0, y1) (integer pixels, no anti-aliasing).
void fill_rect(Image8& image, int x0, int y0, int x1, int y1, Rgb colour, float alpha = 1.0f);

// A disc of `radius` pixels centred at the continuous point (cx, cy).
void fill_disc(Image8& image, float cx, float cy, float radius, Rgb colour, float alpha = 1.0f);

// A ring: the pixels within width / 2 of the circle of `radius` around (cx, cy).
void draw_ring(Image8& image, float cx, float cy, float radius, float width, Rgb colour,
               float alpha = 1.0f);

// A segment of `width` pixels with round caps from (x0, y0) to (x1, y1).
void draw_line(Image8& image, float x0, float y0, float x1, float y1, float width, Rgb colour,
               float alpha = 1.0f);

// Liang-Barsky clipping of the segment (x0, y0)-(x1, y1) to the closed rectangle
// [xmin, xmax] x [ymin, ymax]: false if no part of it lies inside (or a coordinate is not
// finite), else true with the endpoints moved onto the part inside.
bool clip_segment(float& x0, float& y0, float& x1, float& y1, float xmin, float ymin, float xmax,
                  float ymax);

// The near-warm colour map for depth: t = 0 (near) deep red, through orange, yellow, green,
// cyan and blue, to t = 1 (far) indigo; t is clamped to [0, 1], NaN maps to t = 1. Piecewise
// linear in RGB between the 9 anchors colour_map_anchors() at t = k / 8, k = 0..8.
Rgb colour_map(float t);
const std::array<Rgb, 9>& colour_map_anchors();

// Fixed class colours: ids 0..9 are the nuScenes classes in ClassList order (car, truck,
// trailer, bus, construction_vehicle, bicycle, motorcycle, pedestrian, traffic_cone,
// barrier); larger ids cycle through the same 10; a negative id (no class) is light grey.
Rgb class_colour(int class_id);
inline constexpr Rgb kNoClassColour{170, 170, 170};

// Black or white, whichever reads better on `background` (by its luma).
Rgb text_colour_on(Rgb background);

// The built-in font: glyphs of 5 x 9 pixels (7 above the baseline, 2 for descenders) on an
// advance of 6, scaled by an integer `scale`; printable ASCII, anything else is drawn as '?'.
// (x, y) is the top-left corner of the first glyph cell, in integer pixels; newlines are not
// interpreted. Returns the width drawn.
inline constexpr int kGlyphWidth = 5, kGlyphHeight = 9, kGlyphAdvance = 6;
int text_width(std::string_view text, int scale);
inline int text_height(int scale) {
  return kGlyphHeight * scale;
}
int draw_text(Image8& image, int x, int y, std::string_view text, Rgb colour, int scale = 1);

}  // namespace mvp::tools
