def all_targets():
    return data_targets()
