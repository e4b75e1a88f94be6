"""Depth-CNN and Pose-CNN of the paper's first stage (Monodepth2-style, ResNet-18-like, torch only).

``config``: DepthNetConfig, PoseNetConfig (torch-free); ``resnet_encoder``: the shared encoder;
``depth_net``: DepthNet (depth and explainability); ``pose_net``: PoseNet (``T_prev_cur``);
``checkpoint``: save / load both networks in one file.  Pipeline hooks::

    depth_net, pose_net = load_networks(path)               # docvo.networks.checkpoint; eval mode
    depth, explainability = depth_net.predict(image)        # (B,1,H,W) metres, (B,1,H,W) in (0,1)
    T_prev_cur = pose_net.predict(image_prev, image_cur)    # (B,4,4), points of cur into prev
"""
