"""``kinskel view``: a local web page that shows a USD file's mesh, skeleton, markers and
animation (three.js, vendored in ``three/``), places markers, rigs and saves."""
