# The choice of a scans candidate from session 25 on (issue 14): promote-organic.yaml's 1,280
# validation pairs with the 256 cut virtual scans of unseen organic shapes beside them
# (datagen-val-organic-cut.yaml: each view cut to 70%, the kind of real pair v15 is weakest on).
# `rocnet evaluate --config` with this file scores the newest @candidate of rocnet-scans-turn90
# and the current @champion on the same 1,536 pairs, and moves @champion to the candidate only
# when it registers more of them (recall at 5 deg, 0.05r; pipelines/promotion.py). Chosen
# before v18 was measured.
model: models:/rocnet-scans-turn90@candidate
data: runs/scans/shards/val-large-scans,runs/scans/shards/val-large-lowoverlap,runs/scans/shards/val-large-partial,runs/scans/shards/val-organic-scans,runs/scans/shards/val-organic-lowoverlap,runs/scans/shards/val-organic-cut
methods: [rocnet, fpfh_ransac]
promote: true
out: runs/scans/eval-promote-cut
tracking_uri: sqlite:///runs/scans/mlruns.db
