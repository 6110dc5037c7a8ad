// A sphere's silhouette as seen from the eye, shared by the two ways of drawing the spheres
// (prepended to sphere.vert and sphere_splat.comp): the impostor's quad and the compute
// passes' box of pixels span the same slopes.
// The slopes (x / -z) of the two lines from the eye that touch a circle of centre (u, w),
// w < 0, and radius r in one plane through the view axis: tan(a -+ b), tan a = u / -w, sin b =
// r / |(u, w)|. False where the eye is inside the circle or a tangent is 90 degrees off axis.
bool tangents(float u, float w, float r, out vec2 s) {
  float d2 = u * u + w * w - r * r;
  if (d2 <= 0.0 || w >= 0.0) return false;
  float ta = u / -w, tb = r / sqrt(d2);
  float lo = 1.0 + ta * tb, hi = 1.0 - ta * tb;
  if (lo <= 0.0 || hi <= 0.0) return false;
  s = vec2((ta - tb) / lo, (ta + tb) / hi);
  return true;
}
