// Case 8 of CASES.md: dynamic branching in glass (Ha & Bobaru). A plate
// 100 x 40 mm (x from 0 to 100 mm, y from -20 to 20 mm) with a notch along
// y = 0 from the left edge to x = 50 mm. Units: metres.
//
// Physical groups: surface "plate"; curves "bottom", "right", "top", "left"
// (the left edge in two parts, below and above the notch's mouth); the
// notch curve "notch" (from the mouth to the tip). Not embedded: the
// particle code cuts bonds geometrically.
DefineConstant[
  L = {0.100, Name "Plate length (m)"},
  H = {0.040, Name "Plate height (m)"},
  a = {0.050, Name "Notch length (m)"},
  lc = {0.002, Name "Mesh size lc (m)"}
];

Point(1) = {0, -H/2, 0, lc};
Point(2) = {L, -H/2, 0, lc};
Point(3) = {L,  H/2, 0, lc};
Point(4) = {0,  H/2, 0, lc};
Point(5) = {0,  0,   0, lc};
Line(1) = {1, 2};
Line(2) = {2, 3};
Line(3) = {3, 4};
Line(4) = {4, 5};
Line(5) = {5, 1};
Curve Loop(1) = {1, 2, 3, 4, 5};
Plane Surface(1) = {1};

Point(6) = {a, 0, 0, lc};
Line(6) = {5, 6};

Physical Surface("plate") = {1};
Physical Curve("bottom") = {1};
Physical Curve("right") = {2};
Physical Curve("top") = {3};
Physical Curve("left") = {4, 5};
Physical Curve("notch") = {6};

Mesh.Algorithm = 6;
Mesh.RecombineAll = 1;
Mesh.SubdivisionAlgorithm = 1;
