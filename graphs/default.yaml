# The paper's pipeline (Vanakittistien et al., CAVW 2019) with the paper's defaults.
#
# Reads:  a capture folder of eight photos 000.jpg .. 315.jpg (45 degrees apart), with a few
#         user strokes per view (NNN.strokes.png) or ready masks (NNN.mask.png); views
#         without either get an automatic first guess.
# Writes: hair.apx (NVIDIA HairWorks guides), growth_mesh.fbx (the growth mesh + head for
#         the HairWorks viewer / engines), hair.tfx (AMD TressFX), hair.usda (USD
#         BasisCurves), strands.ply (polylines), pictures/ for people, and stages/ (each
#         stage's output, read by hairgraph-eval).
#
#   hairgraph run graphs/default.yaml --capture samples/bob --out out
version: 1
description: photos + strokes -> HairWorks guides (the paper's pipeline, paper defaults)
nodes:
  # The automatic first guess (face, silhouette, texture) needs the photo only: it stays
  # cached when a view's strokes change, and that view's segment reruns GrabCut alone.
  guess:
    type: guess
    foreach: views
    inputs:
      image: capture.image
      mask: capture.mask
  segment:
    type: segment
    foreach: views
    inputs:
      image: capture.image
      strokes: capture.strokes
      mask: capture.mask
      guess: guess.guess
      face: guess.face
    # dark_locks (ours; the node's default is off): the dense dark locks GrabCut lost beside
    # the mask (the far side's, in a turned face's shadow) are added back (nodes/segment/
    # README.md, "Dark locks beside the mask"): mean mask IoU harolongo 0.844 -> 0.886, curly
    # 0.880 -> 0.902 (045 0.717 -> 0.819), long 0.916 -> 0.924. End to end (every true
    # strand, session 12's captures, F1 @5 mm / guides > 2 cm out): harolongo 0.706 ->
    # 0.736, curly 0.209 / 5 -> 0.212 / 1, long 0.783 -> 0.797, the others within 0.0034.
    # Long's 0.800 -> 0.776 of session 11 was the hull grid's alignment noise: over hull
    # resolutions 86-94 long's F1 spreads over 0.06 either way (nodes/trace/README.md,
    # "Grid-alignment noise").
    # The mask and the silhouette (ours; nodes/segment/README.md, "Mask and silhouette"): the
    # mask, which people check and hairgraph-eval scores, takes the sparse tips over the
    # backdrop (reach) and drops the veil over the skin under half hair (a third where a face
    # was found), as the truth's rule; the 3D stages below take the silhouette, which keeps
    # both as before (the veil's strands are real, and the hull would carve them). Mask IoU
    # with no strokes: views >= 0.85 53 -> 54 of 56 (curly 045 0.840 -> 0.866), mean curly
    # 0.900 -> 0.917, wavy 0.888 -> 0.904, short 0.939 -> 0.947; the strands are the same.
    # veil_far (segment version 17): the mask drops, pixel by pixel, the skin-coloured pixels
    # of a veil beyond the veil rule's skin reach (behind a profile's ear, the sparse crown):
    # harolongo 090 0.807 -> 0.818, short 135 0.935 -> 0.950; the silhouette keeps them.
    # clothes (segment version 18): the mask adds the strands over dark clothes where no face
    # was found: wavy 180 0.888 -> 0.909, curly 180 0.888 -> 0.903; the silhouette does not.
    # veil_local, veil_smooth (segment version 20): the far veil's pixels unmixed against the
    # skin beside them, and smooth shaded skin (an ear's folds) that the veil rule kept:
    # harolongo 090 0.818 -> 0.842, curly 270 0.905 -> 0.922; the silhouette keeps them.
    # Segment version 21: the far veil also where the skin near is shaded as dark as the hair
    # (harolongo 135 0.848 -> 0.850).
    params: { dark_locks: true, reach: true, veil_share: 0.5, veil_face_share: 0.3, veil_far: true,
              clothes: true, veil_local: true, veil_smooth: true }
  orient2d:
    type: orient2d
    foreach: views
    inputs:
      image: segment.grey
      mask: segment.silhouette
    # The paper refines 3 times; on every synthetic capture measured, refinement only adds
    # wrong patches (nodes/orient2d/README.md). End to end on samples/bob: F1 at 5 mm/30 deg
    # 0.58 with refine 3, 0.72 with refine 0.
    params: { refine: 0 }
  landmarks:
    type: landmarks
    foreach: ["000", "045", "315"]
    inputs:
      image: segment.photo
      manual: capture.landmarks
  pose:
    type: pose
    inputs:
      landmarks: landmarks.landmarks
      head: asset:ict/head.obj
      head_landmarks: asset:ict/landmarks_dlib.txt
      growth: asset:ict/growth_mesh.obj
      manual: capture.pose
      images: segment.photo
  hull:
    type: hull
    inputs:
      masks: segment.silhouette
    # The paper keeps a voxel seen as hair in more than 3 of 8 views. Opposite orthographic
    # views share one silhouette, so that is 2 of 4 directions and the hull bulges into a
    # star 3x the hair's volume; strands then run out into the bulges. More than 5 of 8
    # (measured on samples/bob: hull IoU 0.33 -> 0.50, F1 at 5 mm/30 deg 0.23 -> 0.72).
    params: { min_views: 5 }
  orient3d:
    type: orient3d
    inputs:
      orient: orient2d.orient
      masks: segment.silhouette
      grid: hull.grid
  # diffuse's node defaults (version 4, nodes/diffuse/README.md) flatten the observed outer
  # voxels along the hull where their direction, walked down from the roots, leaves the hull
  # coherently (flatten 1, flatten_deg 60, flatten_leaving, flatten_coherent_deg 25): strands
  # stay in a thin hair layer instead of walking out of it (harolongo F1 @5 mm 0.52 -> 0.62).
  diffuse:
    type: diffuse
    inputs:
      grid: orient3d.grid
      growth: pose.growth
      head: pose.head
  # The posed head rasterised into every view for trace's mask test: it takes no mask, so
  # a rerun after one view's strokes changed keeps it cached (nodes/headdepth/README.md).
  headdepth:
    type: headdepth
    inputs:
      head: pose.head
      images: segment.photo
  trace:
    type: trace
    inputs:
      grid: diffuse.grid
      growth: pose.growth
      masks: segment.silhouette
      head_depth: headdepth.depth
      pose: pose.pose  # depth_max_cm (ours) is measured in template cm
    # Two tests of ours (node defaults; nodes/trace/README.md): depth_max 10 ends tails that
    # turn into the solid core the hull gets below the head; the mask test (mask_views 2,
    # mask_margin 2) ends strands seen off the hair in two views, the head's silhouette
    # counting as hair. Guides > 2 cm out of the true hair (5000 true strands) short 2 -> 0,
    # long 28 -> 0, wavy 26 -> 3, curly 35 -> 18; F1 @5 mm short 0.665 -> 0.691, others +-0.01.
    # Here, the depth slide (ours): up to 12 steps that would break the depth test slide back
    # into the hair layer (hair lying on the shoulders, where the hull is a solid block), but
    # only where at least 16 hull voxels lie below (not tails near the hull's bottom, which
    # would run on below the hair's end); and theta_max 60 (the paper: 50). Every true
    # strand, F1 @5 mm (segment version 6): short 0.757, bob 0.792 -> 0.815, long 0.516 ->
    # 0.620, wavy 0.657 -> 0.658, curly 0.191 -> 0.193; guides > 2 cm out unchanged
    # (0 / 0 / 0 / 1 / 0).
    # And the depth test in template cm (4.25 cm through the pose's scale) instead of 10
    # voxels: the grid spans the hair's box, so 10 voxels were 3.1 cm on short and 6.0 cm
    # on long, where strands from the lowest nape and side roots ran down the hollow between
    # the neck and the curtain. Every true strand, F1 @5 mm / guides > 2 cm out (main
    # 6a7aeee): long 0.703 / 4 -> 0.746 / 0, wavy 0.702 / 5 -> 0.710 / 0, curly 0.216 / 2 ->
    # 0.213 / 2, harolongo 0.535 -> 0.533; short, bob and sintel unchanged.
    # And the fall (ours): where the depth test would end a strand clear of the head (below
    # its lowest slice, not under it) with at least 30 hull voxels below (hair over the back
    # and shoulders, whose hull is a solid block), the strand falls straight down to the
    # hull's bottom instead. Long F1 @5 mm 0.745 -> 0.765, guides > 2 cm out 0 -> 0
    # (nodes/trace/README.md, "Fall").
    # And the body test (ours): a strand ends before its first point in the body below the
    # neck's cut (the columns whose lowest head voxel lies at most 3.5 cm above the head's
    # lowest slice, below that voxel), which inside_head does not reach: with the truer masks
    # of two rounds of strokes, nape tails ran into it (nodes/trace/README.md, "Body test").
    # And the bust (ours): the head mesh is a bust open below, its inside continued straight
    # down is body too (diffuse's below_bust: the columns crossing it an odd number of times,
    # below their lowest crossing): side strands on long hair ran into the chest under the
    # shoulders.
    # And the layer start as a retry (ours, issue 6): a root whose paper strand is shorter than
    # 6 cm and whose hull layer above it is thinner than 1.8 cm is traced again leaving the
    # scalp at most atan(thickness / 6 cm): the crown's stubs, which climbed out of the thin
    # top layer at once, lie in it instead; every other strand stays the paper's (on every
    # thin root, session 11, short's crown strands ran on down the side of the head, -0.02).
    # Every true strand, F1 @5 mm / guides under 3 cm: short 0.890 / 20 -> 0.889 / 12, bob
    # 0.893 / 13 -> 0.897 / 6, long 0.780 / 12 -> 0.783 / 3, wavy 0.751 / 11 -> 0.762 / 4;
    # guides > 2 cm out unchanged (nodes/trace/README.md, "Layer retry").
    # And the drape (ours, issue 6): where the body test, or the depth test within 8 voxels
    # above the body's top, would end a strand (long and wavy hair reaching the shoulders,
    # where the hull is solid over the body), it slides down the body's top instead, one
    # voxel above it (up to 40 steps), goes on outward and down at 45 deg for 6 voxels past
    # the body's edge and falls straight down: the side curtains draped over the shoulders.
    # Every true strand, F1 @5 mm (main e445e65, dark_locks on): long 0.797 -> 0.813, wavy
    # 0.761 -> 0.809, harolongo +0.0004, sintel 0.000; short, bob and curly unchanged (same
    # bytes); guides > 2 cm out unchanged, 0 (nodes/trace/README.md, "Drape").
    # And the hang test (ours, issue 6): below the jaw, beside the neck or under the jaw, and
    # clear above the body, nothing holds hair up: a step more than 70 deg from straight down
    # there ends the strand (curly's nape strands ran forward under the jaw through the solid
    # hull its masks give). Curly over hull resolutions 86-94, 5000 true strands: guides > 2
    # cm out 3.1 -> 0.4 a grid, F1 @5 mm -0.003; bob +0.005 to +0.008; short, long, wavy
    # within 0.001 (nodes/trace/README.md, "Hang test").
    params: { slide_steps: 12, slide_below: 16, theta_max: 60, depth_max_cm: 4.25, fall_below: 30,
              body_cm: 3.5, body_bust: true, layer_cm: 1.8, layer_ahead_cm: 6, layer_retry_cm: 6,
              drape_steps: 40, drape_gap: 8, drape_out: 6, hang_deg: 70 }
  trim:
    type: trim
    inputs:
      strands: trace.strands
      pose: pose.pose  # u_depth (ours, 2 cm) is measured in template cm
  export:
    type: export
    inputs:
      strands: trim.strands
      pose: pose.pose
      growth: asset:ict/growth_mesh.obj
  # The .apx's growth mesh and the head as .fbx: no strands in, so it stays cached when
  # strokes change.
  fbx:
    type: fbx
    inputs:
      growth: asset:ict/growth_mesh.obj
      head: asset:ict/head.obj
  overlay:
    type: overlay
    foreach: views
    inputs:
      photo: segment.photo
      strands: trim.strands
outputs:
  hair.apx: export.apx
  growth_mesh.fbx: fbx.fbx
  hair.tfx: export.tfx
  hair.usda: export.usda
  strands.ply: export.ply
  stages/strands.hgs: export.strands
  pictures/masks/{view}.png: segment.overlay
  pictures/strands/{view}.png: overlay.picture
  stages/masks/{view}.png: segment.mask
  stages/silhouettes/{view}.png: segment.silhouette
  stages/orient/{view}.exr: orient2d.orient
  stages/landmarks/{view}.yaml: landmarks.landmarks
  stages/pose.yaml: pose.pose
  stages/hull.vdb: hull.grid
  stages/orient3d.vdb: orient3d.grid
  stages/diffuse.vdb: diffuse.grid
