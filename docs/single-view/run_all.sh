#!/bin/bash
# Runs detect on every single-view input of ../shared/data; writes JSON + PNG into $1.
B=${B:-target/release/rcvgrasp}
D=../shared/data/scenes
O=$1; mkdir -p $O
run() { name=$1; shift; /usr/bin/time -f "$name wall %e s cpu %U+%S s" $B detect "$@" --top 10 --timings --out $O/$name.json --png $O/$name.png > $O/$name.txt 2>&1; tail -1 $O/$name.txt; grep -E "ordered pairs|single_view |total " $O/$name.txt; }
run graspnet_cheezit_cloud $D/graspnet6dof_cheezit/object_pc.npy --views single
run graspnet_mustard_cloud $D/graspnet6dof_mustard/object_pc.npy --views single
run graspnet_cheezit_depth $D/graspnet6dof_cheezit/depth.npy --intrinsics $D/graspnet6dof_cheezit/K.txt --remove-plane-mm 8
run graspnet_mustard_depth $D/graspnet6dof_mustard/depth.npy --intrinsics $D/graspnet6dof_mustard/K.txt --remove-plane-mm 8
run gqcnn_primesense $D/gqcnn_primesense_single_object/depth_0.npy --intrinsics $D/gqcnn_primesense_single_object/primesense.intr --remove-plane-mm 5
run gqcnn_phoxi_clutter $D/gqcnn_phoxi_clutter/depth_0.npy --intrinsics $D/gqcnn_phoxi_clutter/phoxi.intr --remove-plane-mm 5
run gpd_table_mug $D/gpd/table_mug.pcd --remove-plane-mm 8
run pcl_stereo_mug $D/pcl_table_scene_mug_stereo/table_scene_mug_stereo_textured.pcd --remove-plane-mm 8
# The two gqcnn cameras again with their shipped calibration (autolab .tf, camera -> world): in the
# world frame, whose up (+z) a calibrated mount gives.
run gqcnn_primesense_world $D/gqcnn_primesense_single_object/depth_0.npy --intrinsics $D/gqcnn_primesense_single_object/primesense.intr --extrinsic $D/gqcnn_primesense_single_object/primesense.tf --frame world --up 0,0,1 --remove-plane-mm 5
run gqcnn_phoxi_clutter_world $D/gqcnn_phoxi_clutter/depth_0.npy --intrinsics $D/gqcnn_phoxi_clutter/phoxi.intr --extrinsic $D/gqcnn_phoxi_clutter/phoxi_to_world.tf --frame world --up 0,0,1 --remove-plane-mm 5
# The two gqcnn images again with the object mask that comes with them (segmask_0.png): contacts on
# the masked objects only, the rest of the scene an obstacle.
run gqcnn_primesense_mask $D/gqcnn_primesense_single_object/depth_0.npy --intrinsics $D/gqcnn_primesense_single_object/primesense.intr --mask $D/gqcnn_primesense_single_object/segmask_0.png --remove-plane-mm 5
run gqcnn_phoxi_clutter_mask $D/gqcnn_phoxi_clutter/depth_0.npy --intrinsics $D/gqcnn_phoxi_clutter/phoxi.intr --mask $D/gqcnn_phoxi_clutter/segmask_0.png --remove-plane-mm 5
run gqcnn_phoxi_clutter_world_mask $D/gqcnn_phoxi_clutter/depth_0.npy --intrinsics $D/gqcnn_phoxi_clutter/phoxi.intr --extrinsic $D/gqcnn_phoxi_clutter/phoxi_to_world.tf --frame world --up 0,0,1 --mask $D/gqcnn_phoxi_clutter/segmask_0.png --remove-plane-mm 5
