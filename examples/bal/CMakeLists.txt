# filled by examples/bal
