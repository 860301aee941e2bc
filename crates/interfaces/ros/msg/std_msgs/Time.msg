time data
