// Case 7 of CASES.md: Kalthoff-Winkler. A plate 100 mm deep (x from 0 to
// 100 mm) and 200 mm along the impacted edge (y from 0 to 200 mm); two
// notches from the impacted edge x = 0, at y = 75 and 125 mm, 50 mm long;
// the edge segment between them ("impact") is driven in +x. Units: metres.
//
// Physical groups: surface "plate"; curves "bottom" (y = 0), "right"
// (x = 100 mm), "top" (y = 200 mm), the impacted edge in three parts
// "left_lower" (y < 75 mm), "impact" (75 to 125 mm), "left_upper"
// (y > 125 mm), and the notch curves "notch_lower" and "notch_upper" (from
// the mouth to the tip). The notches are not embedded in the surface: the
// particle code cuts bonds geometrically.
DefineConstant[
  W = {0.100, Name "Plate depth (m)"},
  H = {0.200, Name "Plate length along the impacted edge (m)"},
  y1 = {0.075, Name "Lower notch (m)"},
  y2 = {0.125, Name "Upper notch (m)"},
  a = {0.050, Name "Notch length (m)"},
  lc = {0.004, Name "Mesh size lc (m)"}
];

Point(1) = {0, 0, 0, lc};
Point(2) = {W, 0, 0, lc};
Point(3) = {W, H, 0, lc};
Point(4) = {0, H, 0, lc};
Point(5) = {0, y2, 0, lc};
Point(6) = {0, y1, 0, lc};
Line(1) = {1, 2};
Line(2) = {2, 3};
Line(3) = {3, 4};
Line(4) = {4, 5};
Line(5) = {5, 6};
Line(6) = {6, 1};
Curve Loop(1) = {1, 2, 3, 4, 5, 6};
Plane Surface(1) = {1};

Point(7) = {a, y1, 0, lc};
Point(8) = {a, y2, 0, lc};
Line(7) = {6, 7};
Line(8) = {5, 8};

Physical Surface("plate") = {1};
Physical Curve("bottom") = {1};
Physical Curve("right") = {2};
Physical Curve("top") = {3};
Physical Curve("left_upper") = {4};
Physical Curve("impact") = {5};
Physical Curve("left_lower") = {6};
Physical Curve("notch_lower") = {7};
Physical Curve("notch_upper") = {8};

Mesh.Algorithm = 6;
Mesh.RecombineAll = 1;
Mesh.SubdivisionAlgorithm = 1;
