// Case 5 of CASES.md: a crack that runs at a prescribed speed (Freund's
// problem in a finite plate). A 160 mm x 60 mm plate, x from -L1 to L2, y from
// -H/2 to H/2, with an edge crack along y = 0 from the left edge to the tip at
// the origin (80 mm long). Units: metres.
//
// Physical groups: surface "plate"; curves "bottom", "right", "top", "left"
// (the left edge, split at the crack mouth); crack curve "crack" (from the
// mouth at (-L1, 0) to the tip at the origin). The crack curve is NOT
// embedded in the surface (the particle code cuts bonds geometrically) unless
// embed_crack = 1, which embeds it for the finite element model (to be opened
// by the Crack plugin).
//
// The path the tip runs along is NOT part of this file: it comes from the case
// file's subsection "Crack growth" (default: straight on along +x), and the
// finite element model adds it to the gmsh model itself (embedded, refined
// along and opened with the crack, its nodes tied ahead of the tip), so the
// particle code, which reads this file through geometry::read_domain(), sees
// the initial crack only.
DefineConstant[
  L1 = {0.080, Name "Crack length = distance from the left edge to the tip (m)"},
  L2 = {0.080, Name "Distance from the tip to the right edge (m)"},
  H = {0.060, Name "Plate height H (m)"},
  lc = {0.002, Name "Mesh size lc (m)"},
  embed_crack = {0, Choices {0, 1}, Name "Embed the crack curve in the surface"}
];

// Plate, counter-clockwise from the lower-left corner; the left edge is split
// at the crack mouth so that the mouth is a boundary point.
Point(1) = {-L1, -H/2, 0, lc};
Point(2) = { L2, -H/2, 0, lc};
Point(3) = { L2,  H/2, 0, lc};
Point(4) = {-L1,  H/2, 0, lc};
Point(5) = {-L1,  0,   0, lc};
Line(1) = {1, 2};
Line(2) = {2, 3};
Line(3) = {3, 4};
Line(4) = {4, 5};
Line(5) = {5, 1};
Curve Loop(1) = {1, 2, 3, 4, 5};
Plane Surface(1) = {1};

// Crack, from the mouth to the tip.
Point(6) = {0, 0, 0, lc};
Line(6) = {5, 6};
If (embed_crack)
  Curve{6} In Surface{1};
EndIf

Physical Surface("plate") = {1};
Physical Curve("bottom") = {1};
Physical Curve("right") = {2};
Physical Curve("top") = {3};
Physical Curve("left") = {4, 5};
Physical Curve("crack") = {6};

// All quadrilaterals: frontal-Delaunay (6; 8 crashes in gmsh 4.8), recombined,
// then each element split into quadrilaterals (so the final element size, and
// the boundary segment length, is about lc/2).
Mesh.Algorithm = 6;
Mesh.RecombineAll = 1;
Mesh.SubdivisionAlgorithm = 1;
