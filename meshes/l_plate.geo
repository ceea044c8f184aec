// Case 3 of CASES.md: L-shaped plate with an inclined edge crack. Outer corner
// at the origin; horizontal arm [0, B] x [0, H], vertical arm [0, H] x [0, B]
// (B = 50 mm, H = 20 mm). The re-entrant corner (H, H) is rounded with radius
// R (arc centre (H + R, H + R)). The crack starts at the midpoint of the arc,
// (H + R - R/sqrt(2), H + R - R/sqrt(2)) = (22.929, 22.929) mm, and runs a
// length a in the direction theta (degrees from the x axis; 225 = towards the
// outer corner): tip at (15.858, 15.858) mm. Units: metres.
//
// Physical groups: surface "plate"; curves "clamp" (top edge y = B of the
// vertical arm), "load" (end face x = B of the horizontal arm), "free" (the
// rest, arc included); crack curve "crack" (from the arc midpoint, a point of
// the arc curves and so a boundary mesh vertex, to the tip). The crack curve is
// NOT embedded in the surface (the particle code cuts bonds geometrically)
// unless embed_crack = 1, which embeds it for the finite element model (to be
// opened by the Crack plugin).
DefineConstant[
  B = {0.050, Name "Arm length B (m)"},
  H = {0.020, Name "Arm width H (m)"},
  R = {0.010, Name "Corner radius R (m)"},
  a = {0.010, Name "Crack length a (m)"},
  theta = {225, Name "Crack direction theta (degrees)"},
  lc = {0.001, Name "Mesh size lc (m)"},
  embed_crack = {0, Choices {0, 1}, Name "Embed the crack curve in the surface"}
];

c = H + R; // arc centre (c, c)
Point(1) = {0, 0, 0, lc};
Point(2) = {B, 0, 0, lc};
Point(3) = {B, H, 0, lc};
Point(4) = {c, H, 0, lc};
Point(5) = {c, c, 0, lc};
Point(6) = {c - R/Sqrt(2), c - R/Sqrt(2), 0, lc};
Point(7) = {H, c, 0, lc};
Point(8) = {H, B, 0, lc};
Point(9) = {0, B, 0, lc};
Line(1) = {1, 2};      // bottom
Line(2) = {2, 3};      // end face x = B
Line(3) = {3, 4};      // top of the horizontal arm
Circle(4) = {4, 5, 6}; // arc, first half
Circle(5) = {6, 5, 7}; // arc, second half
Line(6) = {7, 8};      // right side of the vertical arm
Line(7) = {8, 9};      // top edge y = B
Line(8) = {9, 1};      // left side x = 0
Curve Loop(1) = {1, 2, 3, 4, 5, 6, 7, 8};
Plane Surface(1) = {1};

// Crack from the arc midpoint.
Point(10) = {c - R/Sqrt(2) + a*Cos(theta*Pi/180), c - R/Sqrt(2) + a*Sin(theta*Pi/180), 0, lc};
Line(9) = {6, 10};
If (embed_crack)
  Curve{9} In Surface{1};
EndIf

Physical Surface("plate") = {1};
Physical Curve("clamp") = {7};
Physical Curve("load") = {2};
Physical Curve("free") = {1, 3, 4, 5, 6, 8};
Physical Curve("crack") = {9};

// All quadrilaterals: frontal-Delaunay (6; 8 crashes in gmsh 4.8), recombined,
// then each element split into quadrilaterals (so the final element size, and
// the boundary segment length, is about lc/2).
Mesh.Algorithm = 6;
Mesh.RecombineAll = 1;
Mesh.SubdivisionAlgorithm = 1;
