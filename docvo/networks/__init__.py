"""Depth-CNN and Pose-CNN of the paper's first stage (Monodepth2-style, ResNet-18-like, torch only).

Pipeline hooks::

    depth_net, pose_net = load_networks(path)               # eval mode, rebuilt from the file
    depth, explainability = depth_net.predict(image)        # (B,1,H,W) metres, (B,1,H,W) in (0,1)
    T_prev_cur = pose_net.predict(image_prev, image_cur)    # (B,4,4), points of cur into prev
"""

from docvo.networks.checkpoint import load_checkpoint, load_networks, networks_from_checkpoint, save_checkpoint
from docvo.networks.depth_net import DepthNet, DepthNetConfig, DepthOutput, depth_to_disp, disp_to_depth
from docvo.networks.pose_net import PoseNet, PoseNetConfig
from docvo.networks.resnet_encoder import ResNetEncoder

__all__ = [
    "DepthNet",
    "DepthNetConfig",
    "DepthOutput",
    "PoseNet",
    "PoseNetConfig",
    "ResNetEncoder",
    "depth_to_disp",
    "disp_to_depth",
    "load_checkpoint",
    "load_networks",
    "networks_from_checkpoint",
    "save_checkpoint",
]
