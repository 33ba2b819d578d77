"""The filters of MeshLab 1.3.x–2016.12 (meshlabserver's era) mapped to today's pymeshlab filters.

Data only; :mod:`nm_filters.pipelines.legacy_filters` reads it. Every row was read from MeshLab's own
source history (github cnr-isti-vclab/meshlab: each plugin's ``filterName()`` and
``initParameterSet()`` at 2011-02 (1.3.0), 2012-08 (1.3.2), 2014-04 (1.3.3), 2016-02 (1.3.4BETA)
and tag v2016.12, against tag MeshLab-2025.07) and checked against pymeshlab 2025.7's own
parameter declarations. It covers every filter of 2016.12's Cleaning, Remeshing (simplification,
reconstruction, subdivision), Smoothing and Normal (normals, orientation, transforms) classes.

A row is ``(old GUI name, today's pymeshlab filter or None, group, MeshLab versions, spec)``:

* ``params``: the old parameters, ``"Name:Type"`` (``Type`` as in ``.mlx`` files without
  ``Rich``), ``"Name:Type=today"`` where pymeshlab's name is not the old name lowercased;
* ``enums``: old enumeration → its values by the OLD index, ``"old label=today's value"`` where
  the label changed (a script's own ``enum_valN`` labels win over the index);
* ``when``: old parameter → {old value: today's parameters it sets}; a value not listed has no
  counterpart today and is refused;
* ``fixed``: today's parameters the old filter implied;
* ``absolute``: ``RichAbsPerc`` parameters that are not lengths (kept absolute, not made relative);
* ``same``: the name and parameters are today's (pymeshlab reads the script as it is);
* ``drop``: the step does nothing in pymeshlab (it is dropped, with a warning saying why);
* ``refuse``: no faithful successor; the text names the nearest one;
* ``note``: where the meaning differs.
"""

from __future__ import annotations

_TRANSFORM_TAIL = " Freeze:Bool allLayers:Bool ToAll:Bool=alllayers"
_SUBDIV = "Iterations:Int Threshold:AbsPerc Selected:Bool"
_QUADRIC = ("TargetFaceNum:Int TargetPerc:Float QualityThr:Float PreserveBoundary:Bool "
            "BoundaryWeight:Float PreserveNormal:Bool PreserveTopology:Bool OptimalPlacement:Bool "
            "PlanarQuadric:Bool QualityWeight:Bool AutoClean:Bool Selected:Bool")
_QUADRIC_TEX = ("TargetFaceNum:Int TargetPerc:Float QualityThr:Float Extratcoordw:Float "
                "PreserveBoundary:Bool BoundaryWeight:Float OptimalPlacement:Bool PreserveNormal:Bool "
                "PlanarQuadric:Bool Selected:Bool")
_WEIGHT_MODES = ["None (avg)=Simple Average", "By Angle", "By Area", "As defined by N. Max"]

ROWS = [
    # -- cleaning -------------------------------------------------------------------
    ("Remove Duplicated Vertex", "meshing_remove_duplicate_vertices", "cleaning", "1.2–1.3.3", {}),
    ("Remove Duplicate Vertices", "meshing_remove_duplicate_vertices", "cleaning", "1.3.4BETA–2016.12",
     {"same": True}),
    ("Remove Unreferenced Vertex", "meshing_remove_unreferenced_vertices", "cleaning", "1.2–1.3.3", {}),
    ("Remove Unreferenced Vertices", "meshing_remove_unreferenced_vertices", "cleaning",
     "1.3.4BETA–2016.12", {"same": True}),
    ("Remove Duplicate Faces", "meshing_remove_duplicate_faces", "cleaning", "1.3.0–2016.12", {"same": True}),
    ("Remove Zero Area Faces", "meshing_remove_null_faces", "cleaning", "1.3.0–2016.12", {"same": True}),
    ("Merge Close Vertices", "meshing_merge_close_vertices", "cleaning", "1.3.0–2016.12", {"same": True}),
    ("Remove Non Manifold Faces", "meshing_repair_non_manifold_edges", "cleaning", "≤1.2",
     {"fixed": {"method": "Remove Faces"}}),
    ("Remove Non Manifold Vertices", None, "cleaning", "≤1.2",
     {"refuse": "MeshLab replaced it by 'Split Vertexes Incident on Non Manifold Faces' (pymeshlab "
                "meshing_repair_non_manifold_vertices), which splits vertices instead of removing faces; for "
                "the old result select them (compute_selection_by_non_manifold_per_vertex) and remove them "
                "(meshing_remove_selected_vertices)"}),
    ("Remove Faces with edges longer than...", None, "cleaning", "≤1.2",
     {"refuse": "MeshLab replaced it by a selection and a deletion: compute_selection_by_edge_length "
                "(Select Faces with edges longer than...) then meshing_remove_selected_faces"}),
    ("Remove Faces from Non Manifold Edges", "meshing_repair_non_manifold_edges", "cleaning",
     "1.3.2–2016.12", {"fixed": {"method": "Remove Faces"}}),
    ("Split Vertexes Incident on Non Manifold Faces", "meshing_repair_non_manifold_vertices", "cleaning",
     "1.3.2–2016.12", {"params": "VertDispRatio:Float"}),
    ("Remove Isolated folded face by edge flip", "meshing_remove_folded_faces", "cleaning", "1.3.0", {}),
    ("Remove Isolated Folded Faces by Edge Flip", "meshing_remove_folded_faces", "cleaning",
     "1.3.2–2016.12", {"same": True}),
    ("Remove isolated pieces (wrt diameter)", "meshing_remove_connected_component_by_diameter", "cleaning",
     "1.3.0", {"params": "MinComponentDiag:AbsPerc", "fixed": {"removeunref": False},
               "note": "1.3.0 removed the faces only (no removeUnref step): removeunref=False"}),
    ("Remove Isolated pieces (wrt Diameter)", "meshing_remove_connected_component_by_diameter", "cleaning",
     "1.3.2–2016.12", {"same": True}),
    ("Remove isolated pieces (wrt face num)", "meshing_remove_connected_component_by_face_number",
     "cleaning", "1.3.0", {"params": "MinComponentSize:Int", "fixed": {"removeunref": False},
                           "note": "1.3.0 removed the faces only (no removeUnref step): "
                                   "removeunref=False"}),
    ("Remove Isolated pieces (wrt Face Num.)", "meshing_remove_connected_component_by_face_number",
     "cleaning", "1.3.2–2016.12", {"same": True}),
    ("Remove T-Vertices by edge collapse", "meshing_remove_t_vertices", "cleaning", "1.3.0",
     {"params": "Threshold:Float Repeat:Bool", "fixed": {"method": "Edge Collapse"}}),
    ("Remove T-Vertices by Edge Collapse", "meshing_remove_t_vertices", "cleaning", "1.3.2–2016.12",
     {"params": "Threshold:Float Repeat:Bool", "fixed": {"method": "Edge Collapse"}}),
    ("Remove T-Vertices by edge flip", "meshing_remove_t_vertices", "cleaning", "1.3.0",
     {"params": "Threshold:Float Repeat:Bool", "fixed": {"method": "Edge Flip"}}),
    ("Remove T-Vertices by Edge Flip", "meshing_remove_t_vertices", "cleaning", "1.3.2–2016.12",
     {"params": "Threshold:Float Repeat:Bool", "fixed": {"method": "Edge Flip"}}),
    ("Remove vertices wrt quality", "meshing_remove_vertices_by_scalar", "cleaning", "1.3.0",
     {"params": "MaxQualityThr:AbsPerc", "absolute": ("MaxQualityThr",),
      "note": "the threshold is a quality value, not a length: kept absolute"}),
    ("Remove Vertices wrt Quality", "meshing_remove_vertices_by_scalar", "cleaning", "1.3.2–2016.12",
     {"same": True}),
    ("Snap Mismatched Borders", "meshing_snap_mismatched_borders", "cleaning", "1.3.2–2016.12", {"same": True}),
    ("Compact faces", None, "cleaning", "1.3.3–2016.12",
     {"drop": "pymeshlab compacts the mesh after every filter"}),
    ("Compact vertices", None, "cleaning", "1.3.3–2016.12",
     {"drop": "pymeshlab compacts the mesh after every filter"}),
    ("Select Self Intersecting Faces", "compute_selection_by_self_intersections_per_face", "cleaning",
     "1.3.0–2016.12", {"same": True}),
    ("Select non Manifold Edges ", "compute_selection_by_non_manifold_edges_per_face", "cleaning",
     "1.3.0–2016.12", {"same": True}),
    ("Select non Manifold Vertices", "compute_selection_by_non_manifold_per_vertex", "cleaning",
     "1.3.0–2016.12", {"same": True}),
    # -- remeshing, simplification, reconstruction ---------------------------------------
    ("Quadric Edge Collapse Decimation", "meshing_decimation_quadric_edge_collapse", "remeshing",
     "1.2–1.3.3", {"params": _QUADRIC}),
    ("Simplification: Quadric Edge Collapse Decimation", "meshing_decimation_quadric_edge_collapse",
     "remeshing", "1.3.4BETA–2016.12", {"same": True}),
    ("Quadric Edge Collapse Decimation (with texture)",
     "meshing_decimation_quadric_edge_collapse_with_texture", "remeshing", "1.2–1.3.3",
     {"params": _QUADRIC_TEX}),
    ("Simplification: Quadric Edge Collapse Decimation (with texture)",
     "meshing_decimation_quadric_edge_collapse_with_texture", "remeshing", "1.3.4BETA–2016.12",
     {"same": True}),
    ("Clustering decimation", "meshing_decimation_clustering", "remeshing", "1.2–1.3.3",
     {"params": "Threshold:AbsPerc Selected:Bool", "when": {"Selected": {False: {}}},
      "note": "today's filter always works on the whole mesh: Selected=true is refused"}),
    ("Simplification: Clustering Decimation", "meshing_decimation_clustering", "remeshing",
     "1.3.4BETA–2016.12", {"params": "Threshold:AbsPerc Selected:Bool", "when": {"Selected": {False: {}}},
                           "note": "today's filter always works on the whole mesh: Selected=true is "
                                   "refused"}),
    ("Simplfication: MC Edge Collapse", "meshing_decimation_edge_collapse_for_marching_cube_meshes",
     "remeshing", "1.3.0–2016.12", {}),
    ("Ball Pivoting Surface Reconstruction", "generate_surface_reconstruction_ball_pivoting", "remeshing",
     "≤1.2", {"params": "BallRadius:AbsPerc Clustering:Float CreaseThr:Float DeleteFaces:Bool"}),
    ("VCG Reconstruction", "generate_surface_reconstruction_vcg", "remeshing", "≤1.2",
     {"params": "voxSize:AbsPerc subdiv:Int geodesic:Int openResult:Bool"}),
    ("Poisson Reconstruction", None, "remeshing", "≤1.2",
     {"refuse": "MeshLab replaced it by 'Surface Reconstruction: Screened Poisson' "
                "(pymeshlab generate_surface_reconstruction_screened_poisson), another solver with "
                "other parameters (no SolverDivide, no Offset)"}),
    ("Close Holes", "meshing_close_holes", "remeshing", "1.3.0–2016.12", {"same": True}),
    ("Surface Reconstruction: Ball Pivoting", "generate_surface_reconstruction_ball_pivoting", "remeshing",
     "1.3.0–2016.12", {"same": True}),
    ("Surface Reconstruction: VCG", "generate_surface_reconstruction_vcg", "remeshing", "1.3.0–2016.12",
     {"same": True}),
    ("Surface Reconstruction: Poisson", None, "remeshing", "1.3.0–2016.12",
     {"refuse": "MeshLab replaced it by 'Surface Reconstruction: Screened Poisson' "
                "(pymeshlab generate_surface_reconstruction_screened_poisson), another solver with "
                "other parameters (no SolverDivide, no Offset)"}),
    ("Uniform Mesh Resampling", "generate_resampled_uniform_mesh", "remeshing", "1.3.0–2016.12", {"same": True}),
    ("Alpha Complex/Shape", "generate_alpha_shape", "remeshing", "1.3.2–2016.12", {"same": True}),
    ("Convex Hull", "generate_convex_hull", "remeshing", "1.3.2–2016.12",
     {"params": "reorient:Bool", "when": {"reorient": {False: {}, True: {}}},
      "note": "'reorient' is gone: today's hull is always built with outward faces"}),
    ("Voronoi Filtering", "generate_voronoi_filtering", "remeshing", "1.3.2–2016.12", {"same": True}),
    ("Delaunay Triangulation", None, "remeshing", "1.3.2–2016.12",
     {"refuse": "pymeshlab has no Delaunay triangulation of a point set; the nearest is "
                "generate_alpha_shape (Alpha Complex/Shape)"}),
    ("MLS meshing/APSS Advancing Front", None, "remeshing", "1.3.0–2016.12",
     {"refuse": "pymeshlab has no advancing-front MLS meshing; the nearest is generate_marching_cubes_apss"}),
    ("MLS meshing/RIMLS Advancing Front", None, "remeshing", "1.3.0–2016.12",
     {"refuse": "pymeshlab has no advancing-front MLS meshing; the nearest is generate_marching_cubes_rimls"}),
    ("Marching Cubes (APSS)", "generate_marching_cubes_apss", "remeshing", "1.3.0–2016.12", {"same": True}),
    ("Marching Cubes (RIMLS)", "generate_marching_cubes_rimls", "remeshing", "1.3.0–2016.12", {"same": True}),
    ("Zippering", None, "remeshing", "1.3.0–2016.12",
     {"refuse": "pymeshlab has no zippering; merge the layers (generate_by_merging_visible_meshes) "
                "and close the holes (meshing_close_holes) instead"}),
    ("Mesh aging and chipping simulation", None, "remeshing", "1.3.2–2016.12",
     {"refuse": "pymeshlab has no aging filter; the nm filters (nm-filters list) corrupt meshes instead"}),
    ("Points Cloud Movement", "apply_coord_point_cloud_movement_over_mesh", "remeshing", "1.3.2–2016.12",
     {"same": True}),
    ("Curvature flipping optimization", "meshing_edge_flip_by_curvature_optimization", "remeshing",
     "1.3.2–2016.12", {"same": True}),
    ("Planar flipping optimization", "meshing_edge_flip_by_planar_optimization", "remeshing",
     "1.3.2–2016.12", {"same": True}),
    ("Refine User-Defined", "meshing_refine_by_function", "remeshing", "1.3.2–2016.12", {"same": True}),
    ("Tri to Quad by 4-8 Subdivision", "meshing_tri_to_quad_by_4_8_subdivision", "remeshing",
     "1.3.0–2016.12", {"same": True}),
    ("Tri to Quad by smart triangle pairing", "meshing_tri_to_quad_by_smart_triangle_pairing", "remeshing",
     "1.3.0–2016.12", {"same": True}),
    ("Turn into Quad-Dominant mesh", "meshing_tri_to_quad_dominant", "remeshing", "1.3.0–2016.12",
     {"same": True}),
    ("Turn into a Pure-Triangular mesh", "meshing_poly_to_tri", "remeshing", "1.3.2–2016.12", {"same": True}),
    ("Crease Marking with NonFaux Edges", None, "remeshing", "1.3.0–2016.12",
     {"refuse": "MeshLab replaced it by 'Select Crease Edges' (pymeshlab compute_selection_crease_per_edge), "
                "which selects edges instead of marking faux bits"}),
    ("Build a Polyline with NonFaux Edges", None, "remeshing", "1.3.4BETA–2016.12",
     {"refuse": "MeshLab replaced it by 'Build a Polyline from Selected Edges' (pymeshlab "
                "generate_polyline_from_selected_edges), which reads an edge selection instead of faux bits"}),
    ("Vertex Attribute Seam", "meshing_vertex_attribute_seam", "remeshing", "1.3.0–2016.12",
     {"params": "PositionMode:Enum NormalMode:Enum ColorMode:Enum TexcoordMode:Enum",
      "when": {"PositionMode": {0: {}}},
      "enums": {"NormalMode": ["None", "Vertex", "Wedge", "Face"], "ColorMode": ["None", "Vertex", "Wedge", "Face"],
                "TexcoordMode": ["None", "Vertex", "Wedge"]},
      "note": "the 1.3.x PositionMode is gone (positions are per vertex): only its 'None' is taken"}),
    ("Generate Scalar Harmonic Field", "compute_scalar_by_scalar_harmonic_field_per_vertex", "remeshing",
     "1.3.4BETA–2016.12", {"same": True}),
    ("Cut mesh along crease edges", "meshing_cut_along_crease_edges", "normals", "1.3.0–2016.12", {"same": True}),
    # -- subdivision (a part of Remeshing in 2016.12's menus) ------------------------------
    ("Loop Subdivision Surfaces", "meshing_surface_subdivision_loop", "subdivision", "≤1.2",
     {"params": "Threshold:AbsPerc Selected:Bool", "fixed": {"iterations": 1},
      "note": "one subdivision per call, as then: iterations=1"}),
    ("Butterfly Subdivision Surfaces", "meshing_surface_subdivision_butterfly", "subdivision", "≤1.2",
     {"params": "Threshold:AbsPerc Selected:Bool", "fixed": {"iterations": 1},
      "note": "one subdivision per call, as then: iterations=1"}),
    ("Midpoint Subdivision Surfaces", "meshing_surface_subdivision_midpoint", "subdivision", "≤1.2",
     {"params": "Threshold:AbsPerc Selected:Bool", "fixed": {"iterations": 1},
      "note": "one subdivision per call, as then: iterations=1"}),
    ("Catmull-Clark Subdivision Surfaces", None, "subdivision", "≤1.2",
     {"refuse": "MeshLab replaced it by 'Subdivision Surfaces: Catmull-Clark' (pymeshlab "
                "meshing_surface_subdivision_catmull_clark), a true Catmull-Clark with smoothed positions; "
                "the old linear refinement is 'Tri to Quad by 4-8 Subdivision' "
                "(meshing_tri_to_quad_by_4_8_subdivision) applied twice"}),
    ("Subdivision Surfaces: Loop", "meshing_surface_subdivision_loop", "subdivision", "1.3.0–2016.12",
     {"same": True}),
    ("Subdivision Surfaces: Butterfly Subdivision", "meshing_surface_subdivision_butterfly", "subdivision",
     "1.3.0–2016.12", {"same": True}),
    ("Subdivision Surfaces: Midpoint", "meshing_surface_subdivision_midpoint", "subdivision", "1.3.0–2016.12",
     {"same": True}),
    ("Subdivision Surfaces: Catmull-Clark", "meshing_surface_subdivision_catmull_clark", "subdivision",
     "1.3.0–2016.12", {"same": True,
                       "note": "not the same algorithm: 2016.12 applied the linear 4-8 refinement twice "
                               "(new vertices linearly interpolated); today's is a true Catmull-Clark with "
                               "smoothed positions (for the old result run 'Tri to Quad by 4-8 Subdivision' "
                               "twice)"}),
    ("Subdivision Surfaces: LS3 Loop", "meshing_surface_subdivision_ls3_loop", "subdivision",
     "1.3.0–2016.12", {"same": True}),
    # -- smoothing ------------------------------------------------------------------------
    ("Laplacian Smooth", "apply_coord_laplacian_smoothing", "smoothing", "1.2–2016.12", {"same": True}),
    ("HC Laplacian Smooth", "apply_coord_hc_laplacian_smoothing", "smoothing", "1.2–2016.12", {"same": True}),
    ("ScaleDependent Laplacian Smooth", "apply_coord_laplacian_smoothing_scale_dependent", "smoothing",
     "1.2–2016.12", {"same": True}),
    ("Taubin Smooth", "apply_coord_taubin_smoothing", "smoothing", "1.2–2016.12",
     {"params": "lambda:Float=lambda_ mu:Float stepSmoothNum:Int Selected:Bool"}),
    ("TwoStep Smooth", "apply_coord_two_steps_smoothing", "smoothing", "1.2–2016.12", {"same": True}),
    ("Depth Smooth", "apply_coord_depth_smoothing", "smoothing", "1.3.0–2016.12", {"same": True}),
    ("Directional Geom. Preserv.", None, "smoothing", "1.3.0–2016.12",
     {"refuse": "MeshLab replaced it by 'Directional Geom. Preserv.' of another design (pymeshlab "
                "apply_coord_directional_preservation: a stored attribute instead of the step enum)"}),
    ("Laplacian smooth (surface preserve)", "apply_coord_laplacian_smoothing_surface_preserving",
     "smoothing", "1.3.2–2016.12", {"params": "selection:Bool AngleDeg:Float iterations:Int"}),
    ("Geometric Function", "compute_coord_by_function", "smoothing", "1.3.2–1.3.3",
     {"params": "x:String y:String z:String"}),
    ("Per Vertex Geometric Function", "compute_coord_by_function", "smoothing", "1.3.4BETA–2016.12",
     {"same": True}),
    ("Vertex Linear Morphing", "compute_coord_linear_morphing", "smoothing", "1.3.0–2016.12", {"same": True}),
    ("UnSharp Mask Geometry", "apply_coord_unsharp_mask", "smoothing", "1.3.0–2016.12", {"same": True}),
    ("UnSharp Mask Normals", "apply_normal_unsharp_mask_per_vertex", "smoothing", "1.3.0–2016.12", {"same": True}),
    ("UnSharp Mask Quality", "apply_scalar_unsharp_mask_per_vertex", "smoothing", "1.3.0–2016.12", {"same": True}),
    ("UnSharp Mask Color", "apply_color_unsharp_mask_per_vertex", "smoothing", "1.3.0–2016.12", {"same": True}),
    ("Smooth vertex quality", "apply_scalar_smoothing_per_vertex", "smoothing", "1.3.0", {"same": True}),
    ("Smooth Vertex Quality", "apply_scalar_smoothing_per_vertex", "smoothing", "1.3.2–2016.12", {"same": True}),
    ("Smooth Face Normals", "apply_normal_smoothing_per_face", "smoothing", "1.3.0–2016.12", {"same": True}),
    ("Fractal Displacement", "apply_coord_fractal_displacement", "smoothing", "1.3.0–2016.12", {"same": True}),
    ("Craters Generation", "apply_coord_craters_from_point_cloud", "smoothing", "1.3.0–2016.12", {"same": True}),
    ("MLS projection (APSS)", "compute_mls_projection_apss", "smoothing", "1.3.0–2016.12", {"same": True}),
    ("MLS projection (RIMLS)", "compute_mls_projection_rimls", "smoothing", "1.3.0–2016.12", {"same": True}),
    ("Geometric Cylindrical Unwrapping", "generate_cylindrical_unwrapping", "smoothing", "1.3.0–2016.12",
     {"same": True}),
    # -- normals, curvature, orientation ------------------------------------------------
    ("Recompute Face Normals", "compute_normal_per_face", "normals", "1.3.0–1.3.2", {}),
    ("Compute Face Normals", "compute_normal_per_face", "normals", "1.3.3", {}),
    ("Re-Compute Face Normals", "compute_normal_per_face", "normals", "1.3.4BETA–2016.12", {"same": True}),
    ("Recompute Per-Quad Face Normals", "compute_normal_polygon_mesh_per_face", "normals", "1.3.0–1.3.2", {}),
    ("Compute Per-Quad Face Normals", "compute_normal_polygon_mesh_per_face", "normals", "1.3.3", {}),
    ("Compute Per-Polygon Face Normals", "compute_normal_polygon_mesh_per_face", "normals", "1.3.4BETA", {}),
    ("Re-Compute Per-Polygon Face Normals", "compute_normal_polygon_mesh_per_face", "normals", "2016.12",
     {"same": True}),
    ("Recompute Vertex Normals", "compute_normal_per_vertex", "normals", "1.3.0–1.3.2",
     {"fixed": {"weightmode": "Simple Average"}}),
    ("Recompute Angle Weighted Vertex Normals", "compute_normal_per_vertex", "normals", "1.3.0",
     {"fixed": {"weightmode": "By Angle"}}),
    ("Recompute Weighted Vertex Normals", "compute_normal_per_vertex", "normals", "1.3.0",
     {"fixed": {"weightmode": "As defined by N. Max"}}),
    ("Compute Vertex Normals", "compute_normal_per_vertex", "normals", "1.3.3",
     {"params": "weightMode:Enum", "enums": {"weightMode": _WEIGHT_MODES}}),
    ("Re-Compute Vertex Normals", "compute_normal_per_vertex", "normals", "1.3.4BETA–2016.12",
     {"params": "weightMode:Enum", "enums": {"weightMode": _WEIGHT_MODES},
      "note": "the enumeration's order changed (2016.12: 1 = By Angle, 2 = By Area; today the reverse)"}),
    ("Normalize Face Normals", "apply_normal_normalization_per_face", "normals", "1.3.0–2016.12", {"same": True}),
    ("Normalize Vertex Normals", "apply_normal_normalization_per_vertex", "normals", "1.3.0–2016.12",
     {"same": True}),
    ("Compute normals for point sets", "compute_normal_for_point_clouds", "normals", "1.3.0–2016.12",
     {"same": True}),
    ("Smooths normals on a point sets", "apply_normal_point_cloud_smoothing", "normals", "1.3.2–2016.12",
     {"params": "K:Int useDist:Bool"}),
    ("Re-Orient all faces coherentely", "meshing_re_orient_faces_coherently", "normals", "1.2–2016.12", {}),
    ("Invert Faces Orientation", "meshing_invert_face_orientation", "normals", "1.2–2016.12", {"same": True}),
    ("Compute curvature principal directions", "compute_curvature_principal_directions_per_vertex",
     "normals", "1.3.0–2016.12",
     {"params": "Method:Enum CurvatureType:Enum=curvcolormethod Autoclean:Bool",
      "enums": {"Method": ["Taubin approximation", "Principal Component Analysis", "Normal Cycles",
                           "Pseudoinverse Quadric Fitting=Quadric Fitting"],
                "CurvatureType": ["Mean Curvature", "Gaussian Curvature", "None"]},
      "note": "the old 'Pseudoinverse Quadric Fitting' (index 3) is today's 'Quadric Fitting'"}),
    ("Discrete Curvatures", "compute_scalar_by_discrete_curvature_per_vertex", "normals", "1.2–2016.12",
     {"same": True}),
    ("Per Vertex Normal Function", "compute_normal_by_function_per_vertex", "normals", "1.3.4BETA–2016.12",
     {"same": True}),
    ("Reorient vertex normals using cameras", "compute_normal_from_cameras_per_vertex", "normals",
     "1.3.3–1.3.4BETA", {}),
    ("Re-Orient vertex normals using cameras", "compute_normal_from_cameras_per_vertex", "normals",
     "2016.12", {"same": True}),
    # -- transforms (Normal class in 2016.12) -----------------------------------------------
    ("Apply Transform", None, "transform", "≤1.2",
     {"refuse": "MeshLab split it into 'Transform: Scale', 'Transform: Move, Translate, Center' and "
                "'Transform: Rotate' (pymeshlab compute_matrix_from_scaling_or_normalization, "
                "compute_matrix_from_translation, compute_matrix_from_rotation)"}),
    ("Transform: Scale", "compute_matrix_from_scaling_or_normalization", "transform", "1.3.0–1.3.3",
     {"params": "axisX:DynamicFloat axisY:DynamicFloat axisZ:DynamicFloat uniformFlag:Bool scaleCenter:Enum "
                "customCenter:Point3f unitFlag:Bool" + _TRANSFORM_TAIL,
      "enums": {"scaleCenter": ["origin", "barycenter", "custom point"]}}),
    ("Transform: Scale, Normalize", "compute_matrix_from_scaling_or_normalization", "transform",
     "1.3.4BETA–2016.12", {"same": True}),
    ("Transform: Move, Translate, Center", "compute_matrix_from_translation", "transform", "1.3.0–1.3.3",
     {"params": "axisX:DynamicFloat axisY:DynamicFloat axisZ:DynamicFloat centerFlag:Bool" + _TRANSFORM_TAIL,
      "when": {"centerFlag": {False: {}, True: {"traslmethod": "Center on Layer BBox"}}},
      "note": "centerFlag=true (translate the bounding box centre to the origin) is today's "
              "traslmethod='Center on Layer BBox'"}),
    ("Transform: Translate, Center, set Origin", "compute_matrix_from_translation", "transform",
     "1.3.4BETA–2016.12",
     {"params": "traslMethod:Enum axisX:DynamicFloat axisY:DynamicFloat axisZ:DynamicFloat newOrigin:Point3f"
                + _TRANSFORM_TAIL,
      "enums": {"traslMethod": ["XYZ translation", "Center on BBox=Center on Scene BBox", "Set new Origin"]},
      "note": "the enumeration grew ('Center on Layer BBox' came in at index 2): 2016.12's index 2 "
              "is today's 'Set new Origin'"}),
    ("Transform: Rotate", "compute_matrix_from_rotation", "transform", "1.3.0–2016.12",
     {"params": "rotAxis:Enum rotCenter:Enum angle:DynamicFloat customAxis:Point3f customCenter:Point3f "
                "snapFlag:Bool snapAngle:Float" + _TRANSFORM_TAIL,
      "enums": {"rotAxis": ["X axis", "Y axis", "Z axis", "custom axis"],
                "rotCenter": ["origin", "barycenter", "custom point"]}}),
    ("Transform: Rotate to Fit to a plane", "compute_matrix_by_fitting_to_plane", "transform",
     "1.3.4BETA–2016.12", {"same": True}),
    ("Transform: Align to Principal Axis", "compute_matrix_by_principal_axis", "transform", "1.3.0–2016.12",
     {"params": "pointsFlag:Bool" + _TRANSFORM_TAIL}),
    ("Transform: Flip and/or swap axis", "apply_matrix_flip_or_swap_axis", "transform", "1.3.0–2016.12",
     {"params": "flipX:Bool flipY:Bool flipZ:Bool swapXY:Bool swapXZ:Bool swapYZ:Bool" + _TRANSFORM_TAIL}),
    ("Freeze Current Matrix", "apply_matrix_freeze", "transform", "1.3.0–1.3.3",
     {"params": "allLayers:Bool"}),
    ("Matrix: Freeze Current Matrix", "apply_matrix_freeze", "transform", "1.3.4BETA–2016.12", {"same": True}),
    ("Reset Current Matrix", "set_matrix_identity", "transform", "1.3.0–1.3.3", {"params": "allLayers:Bool"}),
    ("Matrix: Reset Current Matrix", "set_matrix_identity", "transform", "1.3.4BETA–2016.12", {"same": True}),
    ("Matrix: Invert Current Matrix", "apply_matrix_inverse", "transform", "2016.12", {"same": True}),
    ("Matrix: Set from translation/rotation/scale", "compute_matrix_from_translation_rotation_scale",
     "transform", "2016.12", {"same": True}),
    ("Matrix: Set/Copy Transformation", "set_matrix", "transform", "2016.12", {"same": True}),
]
