# viz: the animations and pictures the docs embed, made from real traces by the same commands a
# student runs (nothing here is needed by `make test` or `make demo`).
#   make viz-media   writes out/viz/: teaching and city traces, GIF and MP4 of the steps, 3D PNGs
VIZ_OUT := out/viz

.PHONY: viz-media
viz-media: $(STAMP)
	$(BIN)/ploc trace builtin:teaching --leaves adaptive -o $(VIZ_OUT)/teaching.trace --json > /dev/null
	$(BIN)/ploc trace builtin:city --leaves adaptive -o $(VIZ_OUT)/city.trace --json > /dev/null
	$(BIN)/ploc animate $(VIZ_OUT)/teaching.trace -o $(VIZ_OUT)/teaching-steps.gif --fps 2
	$(BIN)/ploc animate $(VIZ_OUT)/teaching.trace -o $(VIZ_OUT)/teaching-steps.mp4 --fps 2 --views scene,step,search
	$(BIN)/ploc animate $(VIZ_OUT)/city.trace -o $(VIZ_OUT)/city-steps.gif --fps 3 --detail 2
	$(BIN)/ploc render $(VIZ_OUT)/city.trace -o $(VIZ_OUT)/city-3d.png
	$(BIN)/ploc render $(VIZ_OUT)/teaching.trace -o $(VIZ_OUT)/teaching-3d.png
