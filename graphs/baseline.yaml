# The naive baseline of issue 7's quality table (bench/quality.py): the default graph with
# trace + trim replaced by comb, which hangs one straight strand from each growth-mesh vertex
# (a short step along the root normal, then straight down -Y until the strand leaves the
# visual hull). Everything above the strands (segment, orient2d, landmarks, pose, hull,
# orient3d, diffuse) is the default graph's, so with a shared --cache only comb and export run.
#
# Reads:  the same capture as graphs/default.yaml (photos + strokes or masks).
# Writes: the same products as graphs/default.yaml (hair.apx, growth_mesh.fbx, hair.tfx,
#         hair.usda, strands.ply, stages/ for hairgraph-eval), with the baseline's strands.
#
#   hairgraph run graphs/baseline.yaml --capture samples/bob --out out-baseline
version: 1
description: the naive baseline of the quality table - straight strands combed down from the roots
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
    params: { dark_locks: true, reach: true, veil_share: 0.5, veil_face_share: 0.3, veil_far: true,
              clothes: true, veil_local: true, veil_smooth: true }   # as graphs/default.yaml
  orient2d:
    type: orient2d
    foreach: views
    inputs:
      image: segment.grey
      mask: segment.silhouette
    params: { refine: 0 }   # as graphs/default.yaml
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
    params: { min_views: 5 }   # as graphs/default.yaml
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
  comb:
    type: comb
    inputs:
      growth: pose.growth
      grid: hull.grid
      pose: pose.pose
  export:
    type: export
    inputs:
      strands: comb.strands
      pose: pose.pose
      growth: asset:ict/growth_mesh.obj
  # The .apx's growth mesh and the head as .fbx: no strands in, so it stays cached when
  # strokes change.
  fbx:
    type: fbx
    inputs:
      growth: asset:ict/growth_mesh.obj
      head: asset:ict/head.obj
outputs:
  hair.apx: export.apx
  growth_mesh.fbx: fbx.fbx
  hair.tfx: export.tfx
  hair.usda: export.usda
  strands.ply: export.ply
  stages/strands.hgs: export.strands
  stages/masks/{view}.png: segment.mask
  stages/orient/{view}.exr: orient2d.orient
  stages/landmarks/{view}.yaml: landmarks.landmarks
  stages/pose.yaml: pose.pose
  stages/hull.vdb: hull.grid
  stages/orient3d.vdb: orient3d.grid
  stages/diffuse.vdb: diffuse.grid
