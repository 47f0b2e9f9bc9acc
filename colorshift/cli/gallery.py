"""``colorshift gallery``: the README's gallery of renders, with each image's spectral slope."""

from __future__ import annotations

import click


@click.command()
@click.option("--out", "out_dir", default="docs/gallery", show_default=True, type=click.Path(file_okay=False),
              help="Folder for <scene>-unfiltered.png, <scene>-filtered.png and gallery.json.")
@click.option("--width", type=click.IntRange(32, 8192), default=480, show_default=True, help="Image width, pixels.")
@click.option("--height", type=click.IntRange(32, 8192), default=270, show_default=True, help="Image height, pixels.")
@click.option("--spp", type=click.IntRange(1, 1 << 16), default=32, show_default=True, help="Samples per pixel.")
@click.option("--only", multiple=True, help="Render only this gallery scene (repeatable); the others' "
                                            "rows in gallery.json are kept.")
@click.option("--keep-renders", is_flag=True, help="Keep the full renders (EXR, ground truth) under OUT/renders.")
def gallery(out_dir, width, height, spp, only, keep_renders):
    """Render one image per scene family (unfiltered and filtered) plus the looking-up scene
    (scenes/snell-window.toml), the thesis case 1, and the thesis case 5 in Jerlov I and in
    Jerlov III (veiling light), and print the power-spectrum slope alpha of each
    (colorshift.validation.image_stats; natural scenes: about 2).

    Example: colorshift gallery --out docs/gallery
    """
    from colorshift.validation.gallery import make_gallery

    make_gallery(out_dir, width=width, height=height, spp=spp, only=only, keep_renders=keep_renders,
                 echo=click.echo)
