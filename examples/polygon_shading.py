"""A coarse tessellated sphere (168 triangles) shaded flat, Gouraud and Phong, side by side:
Phong's lighting model (kd 0.55,0.25,0.1, ks 0.5, n 40) under one point light, with an
ambient term (Foley et al. 1990, §16.2: facets under flat shading, Mach bands and a
highlight smeared over the triangles under Gouraud, a round highlight under Phong).

    python examples/polygon_shading.py [OUT.png]     (default polygon_shading.png)
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from brdfkit.models import make_model  # noqa: E402
from brdfkit.render import SHADINGS, render, tessellated_sphere  # noqa: E402
from brdfkit.render.image import display_srgb  # noqa: E402

OUT = sys.argv[1] if len(sys.argv) > 1 else "polygon_shading.png"

brdf = make_model("phong", {"kd": "0.55,0.25,0.1", "ks": 0.5, "n": 40})
# the pole along y: the latitude bands run across the image, as in the lecture's figures
sphere = tessellated_sphere((0.0, 0.0, 0.0), 1.0, brdf, rings=7, segments=14, pole=(0, 1, 0))
fig, axes = plt.subplots(1, 3, figsize=(9, 3.2), layout="constrained")
for ax, shading in zip(axes, SHADINGS, strict=True):
    r = render(brdf, mesh=sphere, shading=shading, lights=["point:-2,2.5,4:1.2"],
               ambient=0.15, ka="0.55,0.25,0.1", size=240)
    ax.imshow(display_srgb(r.values, r.bands))
    ax.set_title(f"{shading} shading", fontsize=11)
    ax.set_axis_off()
fig.suptitle(f"{len(sphere.faces)} triangles, one point light, Phong's lighting model",
             fontsize=10)
fig.savefig(OUT, dpi=100)
print(OUT)
