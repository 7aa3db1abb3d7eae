"""The lecture's picture: one scene under local, direct and global illumination, side by
side, with one camera. Three spheres (red Lambert, gold GGX, white Lambert) on a white
ground, one point light (inverse-square) and a dim sky; local and direct are brdfkit's
lighting equation, global is Mitsuba 3's path tracer with the brdfkit BSDFs.

    python examples/render_triptych.py [OUT.png]     (default docs/images/render_triptych.png)
"""

import sys
from pathlib import Path

from brdfkit.models import make_model
from brdfkit.render import OrthographicCamera, Plane, parse_light, render_scene
from brdfkit.render.environment import UniformEnvironment
from brdfkit.render.modes import LABELS
from brdfkit.render.scene import Attenuation, three_spheres
from brdfkit.render.triptych import write_panels
from brdfkit.spectral.bands import Bands

OUT = Path(sys.argv[1] if len(sys.argv) > 1 else
           Path(__file__).parents[1] / "docs" / "images" / "render_triptych.png")

scene = three_spheres(
    [make_model("lambert", {"albedo": "0.8,0.1,0.08"}),
     make_model("ggx", {"alpha": 0.2, "eta": "Au", "k": 0}),
     make_model("lambert", {"albedo": 0.8})],
    ground=Plane(-1.0, make_model("lambert", {"albedo": 0.8})),
    lights=[parse_light("point:-2,3,4:60")], attenuation=Attenuation.parse("inverse-square"),
    environment=UniformEnvironment(0.1))
camera = OrthographicCamera.framing(*scene.extent(), height=160, margin=0.3)
panels = []
for mode in ("local", "direct", "global"):
    r = render_scene(scene, camera, illumination=mode, spp=256, seed=1)
    panels.append((f"{LABELS[mode]}, 256 spp", r.rgb))
write_panels(OUT, panels, Bands.rgb(), metadata={"example": "examples/render_triptych.py"})
print(OUT)
