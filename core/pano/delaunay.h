#pragma once
// The Delaunay triangulation of points in the plane (the continuous depth's facets): the sweep of
// a convex hull around a seed triangle, each new point's triangles flipped until their
// circumcircles are empty (the order of Delaunator, github.com/mapbox/delaunator). O(n log n); it
// replaces OpenCV's Subdiv2D, whose point location walks the whole triangulation.

#include <array>
#include <vector>

#include <opencv2/core/types.hpp>

namespace panoptes::pano {

// The triangles (indices into `points`, counter-clockwise in image coordinates: x right, y down)
// covering the convex hull of the points; of points at the same position only the first is a
// vertex, and a point with a non-finite coordinate is none. Fewer than 3 distinct points, or all
// on one line: no triangle.
std::vector<std::array<int, 3>> DelaunayTriangles(const std::vector<cv::Point2d>& points);

}  // namespace panoptes::pano
