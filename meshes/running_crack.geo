// Case 5 of CASES.md: a crack that runs at a prescribed speed (Freund's problem
// in a finite plate). A plate of width W and height H centred at the origin
// with an edge crack along y = 0 from the left edge to the tip at (tip_x, 0).
// Units: metres.
//
// Physical groups: surface "plate"; curves "bottom", "right", "top", "left"
// (the left edge in two pieces, below and above the crack mouth); crack curve
// "crack" (from the mouth on the left edge to the tip). The crack curve is NOT
// embedded in the surface (the particle code cuts bonds geometrically) unless
// embed_crack = 1, which embeds it for the finite element model.
DefineConstant[
  W = {0.160, Name "Plate width W (m)"},
  H = {0.060, Name "Plate height H (m)"},
  tip_x = {0, Name "x of the crack tip (m)"},
  lc = {0.002, Name "Mesh size lc (m)"},
  embed_crack = {0, Choices {0, 1}, Name "Embed the crack curve in the surface"}
];

// Plate, counter-clockwise from the lower-left corner; the crack mouth (5)
// splits the left edge.
Point(1) = {-W/2, -H/2, 0, lc};
Point(2) = { W/2, -H/2, 0, lc};
Point(3) = { W/2,  H/2, 0, lc};
Point(4) = {-W/2,  H/2, 0, lc};
Point(5) = {-W/2, 0, 0, lc};
Line(1) = {1, 2};
Line(2) = {2, 3};
Line(3) = {3, 4};
Line(4) = {4, 5};
Line(5) = {5, 1};
Curve Loop(1) = {1, 2, 3, 4, 5};
Plane Surface(1) = {1};

// Crack, from the mouth to the tip.
Point(6) = {tip_x, 0, 0, lc};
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
// then each element split into quadrilaterals.
Mesh.Algorithm = 6;
Mesh.RecombineAll = 1;
Mesh.SubdivisionAlgorithm = 1;
