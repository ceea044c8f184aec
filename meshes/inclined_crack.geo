// Case 1 of CASES.md: inclined centre crack. A 30 mm x 60 mm plate centred at
// the origin with a centre crack 2a = 14.14 mm (a = 5 sqrt(2) mm) at
// alpha = 45 degrees from the x axis: tips at (+-5, +-5) mm. Units: metres.
//
// Physical groups: surface "plate"; curves "bottom", "right", "top", "left";
// crack curve "crack" (from the tip at -a(cos alpha, sin alpha) to the tip at
// +a(cos alpha, sin alpha)). The crack curve is NOT embedded in the surface
// (the particle code cuts bonds geometrically) unless embed_crack = 1, which
// embeds it for the finite element model (to be opened by the Crack plugin).
DefineConstant[
  B = {0.030, Name "Plate width B (m)"},
  H = {0.060, Name "Plate height H (m)"},
  a = {0.005*Sqrt(2), Name "Crack half-length a (m)"},
  alpha = {45, Name "Crack angle alpha (degrees)"},
  lc = {0.001, Name "Mesh size lc (m)"},
  embed_crack = {0, Choices {0, 1}, Name "Embed the crack curve in the surface"}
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
Curve Loop(1) = {1, 2, 3, 4};
Plane Surface(1) = {1};

// Crack.
ca = Cos(alpha*Pi/180);
sa = Sin(alpha*Pi/180);
Point(5) = {-a*ca, -a*sa, 0, lc};
Point(6) = { a*ca,  a*sa, 0, lc};
Line(5) = {5, 6};
If (embed_crack)
  Curve{5} In Surface{1};
EndIf

Physical Surface("plate") = {1};
Physical Curve("bottom") = {1};
Physical Curve("right") = {2};
Physical Curve("top") = {3};
Physical Curve("left") = {4};
Physical Curve("crack") = {5};

// All quadrilaterals: frontal-Delaunay (6; 8 crashes in gmsh 4.8), recombined,
// then each element split into quadrilaterals (so the final element size, and
// the boundary segment length, is about lc/2).
Mesh.Algorithm = 6;
Mesh.RecombineAll = 1;
Mesh.SubdivisionAlgorithm = 1;
