
<robot :e="e" xmlns="bxes_ori2iw"/>