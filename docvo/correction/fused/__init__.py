"""correction/fused"""
