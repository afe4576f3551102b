a scene, in prose
