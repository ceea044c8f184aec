// Case 2 of CASES.md: inclined cracks from a central hole. A 30 mm x 60 mm
// plate centred at the origin with a central circular hole of radius r and two
// straight radial cracks from its edge, collinear through the hole centre, tip
// to tip 2a = 15 mm, inclined at alpha degrees from the x axis (0, 30, 45, 60
// in CASES.md). Units: metres.
//
// Physical groups: surface "plate"; curves "bottom", "right", "top", "left",
// "hole"; cracks "crack_1", from the hole edge at r(cos alpha, sin alpha) to
// the tip at a(cos alpha, sin alpha) (for -90 < alpha < 90 the tip with
// x > 0), and "crack_2", from the hole edge at -r(cos alpha, sin alpha) to the
// tip at -a(cos alpha, sin alpha). The crack roots are points of the hole
// curves, so they are mesh vertices of the hole boundary.
// The crack curves are NOT embedded in the surface (the particle code cuts
// bonds geometrically) unless embed_crack = 1, which embeds them for the
// finite element model (to be opened by the Crack plugin).
DefineConstant[
  B = {0.030, Name "Plate width B (m)"},
  H = {0.060, Name "Plate height H (m)"},
  r = {0.0025, Name "Hole radius r (m)"},
  a = {0.0075, Name "Half the tip-to-tip crack length a (m)"},
  alpha = {0, Name "Crack angle alpha (degrees)"},
  lc = {0.0005, Name "Mesh size lc (m)"},
  embed_crack = {0, Choices {0, 1}, Name "Embed the crack curves in the surface"}
];

// Plate, counter-clockwise from the lower-left corner.
Point(1) = {-B/2, -H/2, 0, lc};
Point(2) = { B/2, -H/2, 0, lc};
Point(3) = { B/2,  H/2, 0, lc};
Point(4) = {-B/2,  H/2, 0, lc};
Line(1) = {1, 2};
Line(2) = {2, 3};
Line(3) = {3, 4};
Line(4) = {4, 1};

// Hole: four quarter arcs starting at the root of crack_1.
ca = Cos(alpha*Pi/180);
sa = Sin(alpha*Pi/180);
Point(5) = {0, 0, 0, lc};
Point(6) = { r*ca,  r*sa, 0, lc};
Point(7) = {-r*sa,  r*ca, 0, lc};
Point(8) = {-r*ca, -r*sa, 0, lc};
Point(9) = { r*sa, -r*ca, 0, lc};
Circle(5) = {6, 5, 7};
Circle(6) = {7, 5, 8};
Circle(7) = {8, 5, 9};
Circle(8) = {9, 5, 6};

Curve Loop(1) = {1, 2, 3, 4};
Curve Loop(2) = {5, 6, 7, 8};
Plane Surface(1) = {1, 2};

// Cracks, from the hole edge to the tips.
Point(10) = { a*ca,  a*sa, 0, lc};
Point(11) = {-a*ca, -a*sa, 0, lc};
Line(9) = {6, 10};
Line(10) = {8, 11};
If (embed_crack)
  Curve{9, 10} In Surface{1};
EndIf

Physical Surface("plate") = {1};
Physical Curve("bottom") = {1};
Physical Curve("right") = {2};
Physical Curve("top") = {3};
Physical Curve("left") = {4};
Physical Curve("hole") = {5, 6, 7, 8};
Physical Curve("crack_1") = {9};
Physical Curve("crack_2") = {10};

// All quadrilaterals: frontal-Delaunay (6; 8 crashes in gmsh 4.8), recombined,
// then each element split into quadrilaterals (so the final element size, and
// the boundary segment length, is about lc/2).
Mesh.Algorithm = 6;
Mesh.RecombineAll = 1;
Mesh.SubdivisionAlgorithm = 1;
