# A quick low-resolution preview of the paper's pipeline, for checking strokes and masks
# before the full run: photos at half height (360 rows), a 45-cell grid, fewer landmark
# crops, 4 x 4 kernel supersampling. Same inputs and products as graphs/default.yaml; the
# figures are rougher, the run several times faster.
#
# Reads:  a capture folder of eight photos 000.jpg .. 315.jpg (45 degrees apart), with a few
#         user strokes per view (NNN.strokes.png) or ready masks (NNN.mask.png); views
#         without either get an automatic first guess.
# Writes: hair.apx (NVIDIA HairWorks guides), growth_mesh.fbx (the growth mesh + head for
#         the HairWorks viewer / engines), hair.tfx (AMD TressFX), hair.usda (USD
#         BasisCurves), strands.ply (polylines), pictures/ for people, and stages/ (each
#         stage's output, read by hairgraph-eval).
#
#   hairgraph run graphs/preview.yaml --capture samples/bob --out out-preview
version: 1
description: quick low-resolution preview of the default pipeline
nodes:
  # The automatic first guess (face, silhouette, texture) needs the photo only: it stays
  # cached when a view's strokes change, and that view's segment reruns GrabCut alone.
  guess:
    type: guess
    foreach: views
    inputs:
      image: capture.image
      mask: capture.mask
    params: { working_height: 360 }  # segment's
  segment:
    type: segment
    foreach: views
    inputs:
      image: capture.image
      strokes: capture.strokes
      mask: capture.mask
      guess: guess.guess
      face: guess.face
    params: { working_height: 360, iterations: 3, dark_locks: true, reach: true, veil_share: 0.5,
              veil_face_share: 0.3, veil_far: true, clothes: true, veil_local: true,
              veil_smooth: true }  # as graphs/default.yaml
  orient2d:
    type: orient2d
    foreach: views
    inputs:
      image: segment.grey
      mask: segment.silhouette
    params: { supersample: 4, refine: 0 }
  landmarks:
    type: landmarks
    foreach: ["000", "045", "315"]
    inputs:
      image: segment.photo
      manual: capture.landmarks
    params: { jitter_crops: 8 }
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
    params: { min_views: 5, resolution: 45 }
  orient3d:
    type: orient3d
    inputs:
      orient: orient2d.orient
      masks: segment.silhouette
      grid: hull.grid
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
  stages/orient/{view}.exr: orient2d.orient
  stages/landmarks/{view}.yaml: landmarks.landmarks
  stages/pose.yaml: pose.pose
  stages/hull.vdb: hull.grid
  stages/orient3d.vdb: orient3d.grid
  stages/diffuse.vdb: diffuse.grid
