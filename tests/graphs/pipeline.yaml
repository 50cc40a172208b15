version: 1
description: the whole pipeline on a capture (runtime smoke graph; graphs/default.yaml is the reference)
nodes:
  segment:
    type: segment
    foreach: views
    inputs: { image: capture.image, strokes: capture.strokes, mask: capture.mask }
  landmarks:
    type: landmarks
    foreach: ["000", "045", "315"]
    inputs: { image: segment.photo, manual: capture.landmarks }
  pose:
    type: pose
    inputs:
      landmarks: landmarks.landmarks
      head: asset:ict/head.obj
      head_landmarks: asset:ict/landmarks.txt
      growth: asset:ict/growth_mesh.obj
      manual: capture.pose
      images: segment.photo
  hull:
    type: hull
    inputs: { masks: segment.mask, cameras: pose.cameras }
  orient2d:
    type: orient2d
    foreach: views
    inputs: { image: segment.grey, mask: segment.mask }
  orient3d:
    type: orient3d
    inputs: { orient: orient2d.orient, masks: segment.mask, grid: hull.grid, cameras: pose.cameras }
  diffuse:
    type: diffuse
    inputs: { grid: orient3d.grid, growth: pose.growth, head: pose.head }
  trace:
    type: trace
    inputs: { grid: diffuse.grid, growth: pose.growth, masks: segment.mask, cameras: pose.cameras,
              head: pose.head }
  trim:
    type: trim
    inputs: { strands: trace.strands, pose: pose.pose }
  export:
    type: export
    inputs: { strands: trim.strands, pose: pose.pose, growth: asset:ict/growth_mesh.obj }
  fbx:
    type: fbx
    inputs: { growth: asset:ict/growth_mesh.obj, head: asset:ict/head.obj }
outputs:
  hair.apx: export.apx
  hair.tfx: export.tfx
  hair.usda: export.usda
  growth_mesh.fbx: fbx.fbx
  strands.ply: export.ply
  stages/masks/{view}.png: segment.mask
  stages/orient/{view}.exr: orient2d.orient
  stages/pose.yaml: pose.pose
  stages/hull.vdb: hull.grid
  stages/strands.hgs: export.strands
